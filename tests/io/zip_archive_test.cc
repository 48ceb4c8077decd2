#include "nav/io/archives/zip_archive.h"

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
  EXPECT_EQ(entries[0].index, 0u);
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
              ::testing::AnyOf(HasSubstr("z.zip: member a.txt fails its CRC-32 check"),
                               HasSubstr("z.zip: member a.txt (libzip: ")));
  // A stored member whose CRC does not match.
  std::string stored = MakeZip({{"b.txt", "hello world", 0}});
  stored[30 + 5 + 2] = 'X';
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", stored});
              }),
              HasSubstr("z.zip: member b.txt fails its CRC-32 check (libzip: CRC error)"));
  // A method libzip does not decompress.
  std::string method = MakeZip({{"c.txt", "abc", 0}});
  const std::size_t central = method.find("PK\x01\x02");
  method[central + 10] = 97;  // WavPack
  method[8] = 97;
  EXPECT_THAT(
      ErrorOf([&] {
        ReadZipMembers({"z.zip", method});
      }),
      HasSubstr("z.zip: member c.txt uses compression method 97, which libzip cannot read"));
  // An encrypted member (general purpose flag bit 0).
  std::string encrypted = MakeZip({{"d.txt", "abc", 0}});
  encrypted[encrypted.find("PK\x01\x02") + 8] |= 1;
  encrypted[6] |= 1;
  EXPECT_THAT(ErrorOf([&] {
                ReadZipMembers({"z.zip", encrypted});
              }),
              HasSubstr("z.zip: member d.txt is encrypted"));
}

// A zip cut off (a truncated download: no central directory) or with a damaged member: the
// members are found by their local headers and what inflates before the cut or the damage is
// kept; every byte kept is the member's own (after damage, only the blocks before it).
TEST(ZipArchiveTest, CutOffOrDamagedArchiveGivesTheMembersPrefix) {
  const std::string first = Repeated(3000), second = Repeated(400000);
  const std::string zip = MakeZip({{"a.txt", first, 8}, {"b.txt", second, 8}});
  const std::size_t b_at = zip.find("PK\x03\x04", 10);
  ASSERT_NE(b_at, std::string::npos);
  const std::string cut = zip.substr(0, b_at + (zip.find("PK\x01\x02") - b_at) / 2);
  EXPECT_THAT(ErrorOf([&] { ListZipEntries({"z.zip", cut}); }), HasSubstr("cut off"));
  const std::vector<RecoveredZipMember> members = RecoverZipMembers({"z.zip", cut});
  ASSERT_EQ(members.size(), 2u);
  EXPECT_EQ(members[0].bytes->name(), "z.zip:a.txt");
  EXPECT_EQ(members[0].bytes->bytes(), first);
  EXPECT_EQ(members[0].damage, "");
  const std::string_view b = members[1].bytes->bytes();
  EXPECT_GT(b.size(), 10000u);
  EXPECT_LT(b.size(), second.size());
  EXPECT_EQ(b, std::string_view(second).substr(0, b.size()));
  EXPECT_THAT(members[1].damage, HasSubstr(" of 400000 bytes recovered (deflate data ends early"));

  // Damage in b's deflate data, at several places: deflate has no check of its own, so a damaged
  // member gives nothing (rather than garbage); the intact member before it is kept.
  const std::size_t data_end = zip.find("PK\x01\x02");
  for (int k = 1; k < 8; ++k) {
    std::string damaged = zip;
    const std::size_t at = b_at + 50 + (data_end - b_at - 100) * k / 8;
    for (std::size_t i = at; i < at + 64; ++i) damaged[i] = static_cast<char>(k * 37);
    const std::vector<RecoveredZipMember> repaired = RecoverZipMembers({"z.zip", damaged});
    ASSERT_EQ(repaired.size(), 2u);
    EXPECT_EQ(repaired[0].bytes->bytes(), first);
    EXPECT_TRUE(repaired[1].bytes->bytes().empty()) << "damage at " << at;
    EXPECT_THAT(repaired[1].damage, HasSubstr("damaged")) << "damage at " << at;
  }
  // Nothing before a local header: nothing recovered.
  EXPECT_TRUE(RecoverZipMembers({"z.zip", "PK\x03\x04"}).empty());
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
              HasSubstr("z.zip: not a readable zip archive (libzip: "));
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
