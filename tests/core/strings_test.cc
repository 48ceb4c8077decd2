// The shared string functions (nav/core/strings.h).
#include "nav/core/strings.h"

#include <limits>

#include <gtest/gtest.h>

namespace nav {
namespace {

TEST(Strings, PrefixSuffixAndCase) {
  EXPECT_TRUE(StartsWith("field.header", "field."));
  EXPECT_FALSE(StartsWith("fie", "field."));
  EXPECT_TRUE(StartsWith("x", ""));
  EXPECT_TRUE(EndsWith("drive_0.db3", ".db3"));
  EXPECT_FALSE(EndsWith("db3", ".db3"));
  EXPECT_EQ(ToLower("Header.Stamp.SECS_1"), "header.stamp.secs_1");
  EXPECT_EQ(ToUpper("message"), "MESSAGE");
  EXPECT_EQ(ToLower("\xC3\x89t\xC3\xA9"), "\xC3\x89t\xC3\xA9");  // bytes above ASCII unchanged
}

TEST(Strings, TrimWithEachCharacterSet) {
  EXPECT_EQ(Trim("  \t1.5 \t"), "1.5");
  EXPECT_EQ(Trim(" 1.5\r"), "1.5\r");  // spaces and tabs only, by default
  EXPECT_EQ(Trim(" 1.5\r", " \t\r"), "1.5");
  EXPECT_EQ(Trim("\n\v x \f\r", kWhitespace), "x");
  EXPECT_EQ(TrimLeft("  a  "), "a  ");
  EXPECT_EQ(TrimRight("  a  "), "  a");
  EXPECT_EQ(Trim(" \t "), "");
  EXPECT_EQ(Trim(""), "");
}

TEST(Strings, ListsAndJoin) {
  std::string list;
  AppendToList(list, "a");
  AppendToList(list, "b");
  AppendToList(list, "c", "; ");
  EXPECT_EQ(list, "a, b; c");
  EXPECT_EQ(Join({"x", "y", "z"}), "x, y, z");
  EXPECT_EQ(Join({"x", "y"}, " / "), "x / y");
  EXPECT_EQ(Join({}), "");
}

TEST(Strings, SignificantAndFixedDigits) {
  EXPECT_EQ(Significant(1.0 / 3.0), "0.333333");
  EXPECT_EQ(Significant(1234567.0), "1.23457e+06");
  EXPECT_EQ(Significant(60.0), "60");
  EXPECT_EQ(Significant(-0.00012345678, 3), "-0.000123");
  EXPECT_EQ(Significant(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(Significant(-std::numeric_limits<double>::infinity()), "nan");
  EXPECT_EQ(Fixed(2.345, 1), "2.3");
  EXPECT_EQ(Fixed(-1.0, 2), "-1.00");
}

}  // namespace
}  // namespace nav
