// The shared string functions (nav/core/strings.h).
#include "nav/core/strings.h"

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

}  // namespace
}  // namespace nav
