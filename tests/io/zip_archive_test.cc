#include "nav/io/zip_archive.h"

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "common/zip_writer.h"
#include "nav/core/error.h"

namespace nav {
namespace {

using ::testing::HasSubstr;
using testing::MakeZip;
using testing::Repeated;
using testing::ZipMember;

using testing::ErrorOf;

TEST(ZipArchiveTest, ReadsStoredAndDeflatedMembers) {
  const std::string big = Repeated(300000);
  const std::string zip = MakeZip({{"data/", "", 0},
                                   {"data/a.txt", "hello", 0},
                                   {"data/drive.bag", big, 8},
                                   {"empty.txt", "", 8}});
  EXPECT_TRUE(LooksLikeZip(zip));
  const ByteView view{"logs.zip", zip};
  const std::vector<ZipEntry> entries = ListZipEntries(view);
  ASSERT_EQ(entries.size(), 4u);
  EXPECT_TRUE(entries[0].is_directory());
  EXPECT_EQ(entries[2].method, 8);
  EXPECT_EQ(entries[2].size, big.size());
  const std::vector<std::unique_ptr<FileBytes>> members = ReadZipMembers(view);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_EQ(members[0]->name(), "logs.zip:data/a.txt");
  EXPECT_EQ(members[0]->bytes(), "hello");
  EXPECT_EQ(members[1]->name(), "logs.zip:data/drive.bag");
  EXPECT_EQ(members[1]->bytes(), big);
  EXPECT_EQ(members[1]->view().name, "logs.zip:data/drive.bag");
  EXPECT_EQ(members[2]->bytes(), "");
}

TEST(ZipArchiveTest, ReadsZip64Fields) {
  const std::string zip = MakeZip({{"a.bin", Repeated(1000), 8, true}});
  const std::vector<ZipEntry> entries = ListZipEntries({"z.zip", zip});
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].size, 1000u);
  EXPECT_EQ(entries[0].local_header_offset, 0u);
  EXPECT_EQ(ReadZipMembers({"z.zip", zip})[0]->bytes(), Repeated(1000));
}

TEST(ZipArchiveTest, DamagedMembersAreErrorsNamingTheMember) {
  std::string zip = MakeZip({{"a.txt", Repeated(5000), 8}});
  // Flip a byte of the deflate data: inflate fails or the CRC does not match.
  std::string damaged = zip;
  damaged[30 + 5 + 100] ^= 0x55;
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", damaged});
              }),
              ::testing::AnyOf(HasSubstr("member a.txt fails its CRC-32 check"),
                               HasSubstr("member a.txt: deflate data corrupt")));
  // A stored member whose CRC does not match.
  std::string stored = MakeZip({{"b.txt", "hello world", 0}});
  stored[30 + 5 + 2] = 'X';
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", stored});
              }),
              HasSubstr("z.zip: at byte 35: member b.txt fails its CRC-32 check"));
  // An unknown method.
  std::string method = MakeZip({{"c.txt", "abc", 0}});
  const std::size_t central = method.find("PK\x01\x02");
  method[central + 10] = 12;  // bzip2
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", method});
              }),
              HasSubstr("member c.txt uses compression method 12"));
}

TEST(ZipArchiveTest, AbsurdSizeIsAnErrorBeforeAllocating) {
  std::string zip = MakeZip({{"a.txt", Repeated(5000), 8}});
  const std::size_t central = zip.find("PK\x01\x02");
  const std::uint32_t huge = 0xfffffff0u;
  std::memcpy(zip.data() + central + 24, &huge, 4);
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", zip});
              }),
              HasSubstr("claims 4294967280 bytes from"));
}

TEST(ZipArchiveTest, FileLevelErrors) {
  EXPECT_EQ(ErrorOf([] {
              ListZipEntries({"z.zip", ""});
            }),
            "z.zip: at byte 0: empty file, expected a zip archive");
  EXPECT_THAT(ErrorOf([] {
                ListZipEntries({"z.zip", "#ROSBAG V2.0\n and more bytes here"});
              }),
              HasSubstr("no zip end-of-central-directory record"));
  const std::string zip = MakeZip({{"a.txt", Repeated(5000), 8}});
  EXPECT_THAT(ErrorOf([&] {
                ListZipEntries({"z.zip", zip.substr(0, zip.size() - 30)});
              }),
              HasSubstr("no zip end-of-central-directory record: not a zip archive, or cut off"));
  std::string bad_directory = zip;
  const std::uint32_t far = 0x7fffffffu;
  std::memcpy(bad_directory.data() + bad_directory.size() - 6, &far, 4);
  EXPECT_THAT(ErrorOf([&] {
                ListZipEntries({"z.zip", bad_directory});
              }),
              HasSubstr("central directory (offset 2147483647"));
  EXPECT_FALSE(LooksLikeZip("#ROSBAG V2.0\n"));
}

TEST(ZipArchiveRealDataTest, PatelAvishDonutZip) {
  NAV_REQUIRE_SHARED(zip_path, "patel-avish/LAB4/Data/donut.zip");
  const FileBytes zip(zip_path);
  EXPECT_TRUE(LooksLikeZip(zip.bytes()));
  const std::vector<ZipEntry> entries = ListZipEntries(zip.view());
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].name, "donut.bag");
  EXPECT_EQ(entries[0].method, 8);
  EXPECT_EQ(entries[0].size, 4004832u);
  const std::unique_ptr<FileBytes> bag = ReadZipEntry(zip.view(), entries[0]);
  EXPECT_EQ(bag->bytes().substr(0, 13), "#ROSBAG V2.0\n");
}

}  // namespace
}  // namespace nav
