#include "nav/io/zip_archive.h"

#include <zlib.h>

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

template <typename T>
void Put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::string RawDeflate(const std::string& data) {
  z_stream stream{};
  EXPECT_EQ(deflateInit2(&stream, 9, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&stream, data.size()), '\0');
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  stream.avail_in = static_cast<uInt>(data.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  return out;
}

struct Member {
  std::string name;
  std::string contents;
  std::uint16_t method = 8;
  bool zip64 = false;  // sizes and offset saturated in the central header, given in a zip64 extra
};

// A minimal zip writer (local headers, data, central directory, end record) for the tests.
std::string MakeZip(const std::vector<Member>& members) {
  std::string zip;
  std::string directory;
  for (const Member& member : members) {
    const std::string data = member.method == 8 ? RawDeflate(member.contents) : member.contents;
    const std::uint32_t crc =
        static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(member.contents.data()),
                                         static_cast<uInt>(member.contents.size())));
    const std::uint32_t offset = static_cast<std::uint32_t>(zip.size());
    Put<std::uint32_t>(zip, 0x04034b50);
    Put<std::uint16_t>(zip, 20);
    Put<std::uint16_t>(zip, 0);
    Put<std::uint16_t>(zip, member.method);
    Put<std::uint32_t>(zip, 0);  // time, date
    Put<std::uint32_t>(zip, crc);
    Put<std::uint32_t>(zip, static_cast<std::uint32_t>(data.size()));
    Put<std::uint32_t>(zip, static_cast<std::uint32_t>(member.contents.size()));
    Put<std::uint16_t>(zip, static_cast<std::uint16_t>(member.name.size()));
    Put<std::uint16_t>(zip, 0);
    zip += member.name + data;

    std::string extra;
    if (member.zip64) {
      Put<std::uint16_t>(extra, 1);
      Put<std::uint16_t>(extra, 24);
      Put<std::uint64_t>(extra, member.contents.size());
      Put<std::uint64_t>(extra, data.size());
      Put<std::uint64_t>(extra, offset);
    }
    Put<std::uint32_t>(directory, 0x02014b50);
    Put<std::uint16_t>(directory, 45);
    Put<std::uint16_t>(directory, 20);
    Put<std::uint16_t>(directory, 0);
    Put<std::uint16_t>(directory, member.method);
    Put<std::uint32_t>(directory, 0);
    Put<std::uint32_t>(directory, crc);
    Put<std::uint32_t>(directory,
                       member.zip64 ? 0xffffffffu : static_cast<std::uint32_t>(data.size()));
    Put<std::uint32_t>(
        directory, member.zip64 ? 0xffffffffu : static_cast<std::uint32_t>(member.contents.size()));
    Put<std::uint16_t>(directory, static_cast<std::uint16_t>(member.name.size()));
    Put<std::uint16_t>(directory, static_cast<std::uint16_t>(extra.size()));
    Put<std::uint16_t>(directory, 0);  // comment
    Put<std::uint16_t>(directory, 0);  // disk
    Put<std::uint16_t>(directory, 0);  // internal attributes
    Put<std::uint32_t>(directory, 0);  // external attributes
    Put<std::uint32_t>(directory, member.zip64 ? 0xffffffffu : offset);
    directory += member.name + extra;
  }
  const std::uint32_t directory_offset = static_cast<std::uint32_t>(zip.size());
  zip += directory;
  Put<std::uint32_t>(zip, 0x06054b50);
  Put<std::uint16_t>(zip, 0);
  Put<std::uint16_t>(zip, 0);
  Put<std::uint16_t>(zip, static_cast<std::uint16_t>(members.size()));
  Put<std::uint16_t>(zip, static_cast<std::uint16_t>(members.size()));
  Put<std::uint32_t>(zip, static_cast<std::uint32_t>(directory.size()));
  Put<std::uint32_t>(zip, directory_offset);
  Put<std::uint16_t>(zip, 0);
  return zip;
}

std::string Repeated(std::size_t size) {
  std::string text;
  for (std::size_t i = 0; text.size() < size; ++i) text += "line " + std::to_string(i) + "\n";
  text.resize(size);
  return text;
}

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
