// Resource limits of the decoders' compilation step: a definition (from a bag's connection
// record, an MCAP schema or a rosbag2 message_definitions row, i.e. from the file) that declares
// absurd fixed-array sizes is rejected with nav::Error before the steps or columns it implies are
// allocated. (Absurd lengths inside the data are tested with each reader: ros1_bag_test,
// ros1_serialization_test, cdr_test, mcap_test, zip_archive_test.)
#include <chrono>
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/io/cdr.h"
#include "nav/io/message_definition.h"
#include "nav/io/ros1_serialization.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

// The error message of `compile`, which must throw nav::Error within seconds (not after expanding
// billions of steps).
std::string ErrorOf(const std::function<void()>& compile) {
  const auto start = std::chrono::steady_clock::now();
  std::string message = "no error";
  try {
    compile();
  } catch (const Error& error) {
    message = error.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5)) << message;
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

}  // namespace
}  // namespace nav
