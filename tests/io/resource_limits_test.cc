// Resource limits (docs/fuzzing.md):
// - the decoders' compilation step: a definition (from a bag's connection record, an MCAP schema
//   or a rosbag2 message_definitions row, i.e. from the file) that declares absurd fixed-array
//   sizes is rejected with nav::Error before the steps or columns it implies are allocated;
// - sizes a file claims (chunk and member sizes, index counts, CSV header widths): memory follows
//   the data actually present. Each reader runs in a child process whose address space may grow
//   by at most 256 MiB while the file claims 1 GiB or more, so a reader that allocates what a
//   field claims fails there with std::bad_alloc.
// (Absurd lengths inside messages are tested with each reader: ros1_bag_test,
// ros1_serialization_test, cdr_test, mcap_test, zip_archive_test.)
#include <lz4frame.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/byte_writer.h"
#include "common/synthetic_drive.h"
#include "common/test_support.h"
#include "common/zip_writer.h"
#include "nav/core/error.h"
#include "nav/io/archives/zip_archive.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros1/ros1_bag_records.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/text/csv.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

// The error message of `compile`, which must throw nav::Error within a minute: a guard against
// expanding billions of steps (which never ends), not a timing test (a sanitizer build takes
// several seconds for the 10,000 columns a decoder walks before it gives up).
std::string ErrorOf(const std::function<void()>& compile) {
  const auto start = std::chrono::steady_clock::now();
  std::string message = "no error";
  try {
    compile();
  } catch (const Error& error) {
    message = error.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(60)) << message;
  return message;
}

// Definitions of each absurd shape, in both dialects' syntax (the shared parts parse in both).
struct Shape {
  const char* what;
  const char* main;   // text of t/Main
  const char* inner;  // text of t/Inner
  // CDR compiles a skipped fixed array of strings to one counted step (nothing to expand); its
  // length checks then run per message.
  bool cdr_compiles = false;
};
const Shape kShapes[] = {
    {"two billion kept numbers", "float64[2000000000] values\n", "uint8 a\n"},
    {"two billion kept strings", "string[2000000000] names\n", "uint8 a\n"},
    {"a billion nested messages", "t/Inner[1000000000] items\n", "uint8 a\nstring s\n"},
    {"nested fixed arrays multiplying", "t/Inner[100000] items\n", "float32[100000] v\n"},
    {"skipped elements of a sequence", "t/Inner[] items\n", "string[2000000000] s\n", true},
    {"skipped nested elements", "t/Inner[] items\n", "string s\nt/Leaf[1000000000] l\n"},
};

MessageRegistry Registry(RosDialect dialect, const Shape& shape) {
  MessageRegistry registry(dialect);
  registry.AddDefinition("t/Main", shape.main, "test");
  registry.AddDefinition("t/Inner", shape.inner, "test");
  registry.AddDefinition("t/Leaf", "string x\n", "test");
  return registry;
}

TEST(ResourceLimitsTest, Ros1DecoderRejectsAbsurdFixedArraysBeforeAllocating) {
  for (const Shape& shape : kShapes) {
    SCOPED_TRACE(shape.what);
    const MessageRegistry registry = Registry(RosDialect::kRos1, shape);
    MessageTable table;
    EXPECT_THAT(ErrorOf([&] { Ros1Decoder(registry, "t/Main", table); }), HasSubstr("too large"));
  }
}

TEST(ResourceLimitsTest, CdrCodecRejectsAbsurdFixedArraysBeforeAllocating) {
  for (const Shape& shape : kShapes) {
    SCOPED_TRACE(shape.what);
    const MessageRegistry registry = Registry(RosDialect::kRos2, shape);
    EXPECT_THAT(ErrorOf([&] { CdrCodec(registry, "t/Main"); }),
                HasSubstr(shape.cdr_compiles ? "no error" : "too large"));
  }
}

TEST(ResourceLimitsTest, LargeButReasonableFixedArraysStillCompile) {
  // A 1000-element fixed array (e.g. a lidar scan's ranges) is one column per element.
  const Shape shape{"thousand", "float32[1000] ranges\nt/Inner[10] items\n",
                    "float64[9] covariance\nstring s\n"};
  MessageTable table;
  const Ros1Decoder ros1(Registry(RosDialect::kRos1, shape), "t/Main", table);
  EXPECT_EQ(ros1.column_count(), 1000u + 10u * 10u);
  const CdrCodec cdr(Registry(RosDialect::kRos2, shape), "t/Main");
  EXPECT_EQ(cdr.columns().size(), 1000u + 10u * 10u);
}

// t/T0 .. t/T<levels - 1>, each holding two fields of the next type; the last holds a uint8.
MessageRegistry Chain(RosDialect dialect, int levels, bool twice) {
  MessageRegistry registry(dialect);
  for (int i = 0; i < levels; ++i) {
    const std::string next = "t/T" + std::to_string(i + 1);
    registry.AddDefinition("t/T" + std::to_string(i), next + " a\n" + (twice ? next + " b\n" : ""),
                           "test");
  }
  registry.AddDefinition("t/T" + std::to_string(levels), "uint8 v\n", "test");
  return registry;
}

TEST(ResourceLimitsTest, TypesUsingTheNextOneTwiceAreCheckedOnceEach) {
  // 40 levels of "two fields of the next type": 2^40 paths. The completeness check walked every
  // path (a 2 KB definition hung); now each type once. The decoders then reject the 2^40 columns.
  for (const RosDialect dialect : {RosDialect::kRos1, RosDialect::kRos2}) {
    const MessageRegistry registry = Chain(dialect, 40, true);
    EXPECT_EQ(ErrorOf([&] { registry.CheckComplete("t/T0"); }), "no error");
    MessageTable table;
    if (dialect == RosDialect::kRos1) {
      EXPECT_EQ(ErrorOf([&] { registry.Ros1Md5("t/T0"); }), "no error");
      EXPECT_THAT(ErrorOf([&] { Ros1Decoder(registry, "t/T0", table); }), HasSubstr("too large"));
    } else {
      EXPECT_THAT(ErrorOf([&] { CdrCodec(registry, "t/T0"); }), HasSubstr("too large"));
    }
  }
}

TEST(ResourceLimitsTest, MessageTypesNestedTooDeeplyAreRejected) {
  // Every consumer of a definition recurses once per level: a chain of 50,000 types (5 MB of
  // definition) overflowed the stack. 64 levels pass, 65 are an error.
  EXPECT_EQ(ErrorOf([&] { Chain(RosDialect::kRos1, 63, false).CheckComplete("t/T0"); }),
            "no error");
  EXPECT_THAT(ErrorOf([&] { Chain(RosDialect::kRos1, 64, false).CheckComplete("t/T0"); }),
              HasSubstr("message type t/T0 nests message types more than 64 levels deep (at "
                        "t/T64)"));
  EXPECT_THAT(ErrorOf([&] { Chain(RosDialect::kRos2, 50000, false).CheckComplete("t/T0"); }),
              HasSubstr("more than 64 levels deep"));
}

// ---------------------------------------------------------------------------------------------
// Sizes claimed by files

using testing::ExpectReadWithinBudget;
using testing::Le;
using testing::RandomBytes;
using testing::ZstdFrameClaiming;

constexpr std::uint64_t kGiB = std::uint64_t{1} << 30;

std::vector<MessageTable> DriveTables() {
  return DriveToTables(testing::MakeCircles(testing::SyntheticOptions{}, 20.0).drive);
}

// Every record of `bag` with op `op`.
std::vector<ros1_bag::Record> Records(const std::string& bag, std::uint8_t op) {
  std::vector<ros1_bag::Record> found;
  std::uint64_t offset = ros1_bag::kMagic.size();
  while (true) {
    ros1_bag::Record record;
    bool truncated = false;
    std::string error;
    if (ros1_bag::ReadRecord(bag, offset, &record, &truncated, &error) !=
        ros1_bag::RecordStatus::kOk) {
      break;
    }
    if (record.op == op) found.push_back(record);
    offset = record.end;
  }
  return found;
}

TEST(ResourceLimitsTest, Ros1IndexClaimingBillionsOfMessagesReservesOnlyWhatTheFileHolds) {
  const std::vector<MessageTable> tables = DriveTables();
  std::string bag = WriteRos1Bag(tables, {Ros1Compression::kNone, 16384});
  const LogContents plain = ReadRos1Bag({"d.bag", bag});
  // Each chunk info record lists (connection, count) pairs: claim 0xF0000000 messages for each.
  const std::vector<ros1_bag::Record> infos = Records(bag, ros1_bag::kOpChunkInfo);
  ASSERT_GT(infos.size(), 1u);
  for (const ros1_bag::Record& info : infos) {
    const std::size_t data = static_cast<std::size_t>(info.data.data() - bag.data());
    for (std::size_t pair = 0; pair < info.data.size() / 8; ++pair) {
      std::memcpy(bag.data() + data + 8 * pair + 4, "\x00\x00\x00\xF0", 4);
    }
  }
  ExpectReadWithinBudget([&] { ReadRos1Bag({"d.bag", bag}); });
  const LogContents claimed = ReadRos1Bag({"d.bag", bag});
  ASSERT_EQ(claimed.tables.size(), plain.tables.size());
  for (std::size_t i = 0; i < claimed.tables.size(); ++i) {
    SCOPED_TRACE(claimed.tables[i].topic);
    EXPECT_EQ(claimed.tables[i].size(), plain.tables[i].size());  // every message still read
    // Reservations capped at twice the file's size per table (8 bytes a value), not the
    // 2 x 0xF0000000 rows the index claims.
    for (const Column& column : claimed.tables[i].columns) {
      EXPECT_LE(column.numbers.capacity() * 8, 2 * bag.size());
    }
  }
}

TEST(ResourceLimitsTest, Ros1ChunkSizeFieldsAreNotAllocatedUpFront) {
  NAV_REQUIRE_ADDRESS_SPACE_LIMIT();
  const std::vector<MessageTable> tables = DriveTables();
  for (const Ros1Compression compression : {Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    std::string bag = WriteRos1Bag(tables, {compression, 16384});
    const LogContents plain = ReadRos1Bag({"d.bag", bag});
    // Every chunk's "size" (uncompressed bytes) field claims just under the 1 GiB limit.
    for (const ros1_bag::Record& chunk : Records(bag, ros1_bag::kOpChunk)) {
      const std::size_t size = bag.find("size=", static_cast<std::size_t>(chunk.offset)) + 5;
      std::memcpy(bag.data() + size, Le(kGiB - 1, 4).data(), 4);
    }
    ExpectReadWithinBudget([&] { ReadRos1Bag({"d.bag", bag}); });
    // The chunks still decompress (to fewer bytes than claimed): nothing is lost.
    const LogContents claimed = ReadRos1Bag({"d.bag", bag});
    ASSERT_EQ(claimed.tables.size(), plain.tables.size());
    EXPECT_EQ(claimed.tables[0].size(), plain.tables[0].size());
  }
}

// An MCAP Chunk record's content: times, uncompressed_size, crc 0 (unchecked), compression,
// records.
std::string McapChunk(std::uint64_t uncompressed_size, const std::string& compression,
                      const std::string& records) {
  return Le(0, 8) + Le(0, 8) + Le(uncompressed_size, 8) + Le(0, 4) + Le(compression.size(), 4) +
         compression + Le(records.size(), 8) + records;
}

std::string Lz4Frame(const std::string& data) {
  std::string frame(LZ4F_compressFrameBound(data.size(), nullptr), '\0');
  const std::size_t n =
      LZ4F_compressFrame(frame.data(), frame.size(), data.data(), data.size(), nullptr);
  EXPECT_FALSE(LZ4F_isError(n));
  frame.resize(n);
  return frame;
}

TEST(ResourceLimitsTest, McapChunkSizesAreNotAllocatedUpFront) {
  NAV_REQUIRE_ADDRESS_SPACE_LIMIT();
  // 1 GiB claimed by 40 KiB of zstd (within zstd's 32768:1) and by 4.5 MiB of lz4 (within 256:1):
  // plausible for the codec, so only decompressing shows the data is not there.
  const std::string zstd =
      testing::RawMcap({{0x06, McapChunk(kGiB, "zstd", ZstdFrameClaiming(kGiB, 40000))}});
  const std::string lz4 =
      testing::RawMcap({{0x06, McapChunk(kGiB, "lz4", Lz4Frame(RandomBytes(4500000)))}});
  for (const std::string* file : {&zstd, &lz4}) {
    ExpectReadWithinBudget([&] { ReadMcap({"c.mcap", *file}, {}); });
    const LogContents contents = ReadMcap({"c.mcap", *file}, {});
    EXPECT_EQ(contents.skipped.Count("mcap: corrupt chunk"), 1u);
    ASSERT_FALSE(contents.warnings.empty());
    EXPECT_THAT(contents.warnings[0].message,
                ::testing::ContainsRegex("zstd data corrupt|lz4 gave"))
        << contents.warnings[0].message;
  }
}

TEST(ResourceLimitsTest, ZipMemberSizeIsNotAllocatedUpFront) {
  NAV_REQUIRE_ADDRESS_SPACE_LIMIT();
  // 1.1 MB of random bytes deflate to about as much: 1 GiB is within deflate's 1032:1.
  std::string zip = testing::MakeZip({{"a.bin", RandomBytes(1100000), 8}});
  std::memcpy(zip.data() + 22, Le(kGiB, 4).data(), 4);                            // local header
  std::memcpy(zip.data() + zip.rfind("PK\x01\x02") + 24, Le(kGiB, 4).data(), 4);  // central
  ExpectReadWithinBudget([&] { ReadZipMembers({"z.zip", zip}); });
  std::string message = "no error";
  try {
    ReadZipMembers({"z.zip", zip});
  } catch (const Error& error) {
    message = error.what();
  }
  EXPECT_THAT(message, HasSubstr("member a.bin inflates to 1100000 bytes, fewer than the "
                                 "1073741824 its header says"));
}

TEST(ResourceLimitsTest, CsvHeaderOfManyFieldsOverShortLinesReservesOnlyWhatTheFileHolds) {
  NAV_REQUIRE_ADDRESS_SPACE_LIMIT();
  // 20,000 header fields over 5 MB of one-field lines: reserving for the rows the lines' length
  // predicts in every column would take over 10 GB.
  std::string csv;
  for (int i = 0; i < 20000; ++i) csv += (i ? ",c" : "c") + std::to_string(i);
  csv += "\n";
  for (int i = 0; i < 2500000; ++i) csv += "1\n";
  ExpectReadWithinBudget([&] { ReadCsv({"wide.csv", csv}); });
}

}  // namespace
}  // namespace nav
