#include "nav/io/simple_yaml.h"

#include <functional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

using testing::ErrorOf;

TEST(SimpleYamlTest, NestedMapsListsAndScalars) {
  const YamlNode root = ParseYaml(
      "# comment\n"
      "top:\n"
      "  plain: hello world  # trailing\n"
      "  quoted: \"a\\nb \\\"q\\\" # not a comment\"\n"
      "  single: 'it''s'\n"
      "  empty: \"\"\n"
      "  none: ~\n"
      "  nested:\n"
      "    deeper: 3\n"
      "  indented_list:\n"
      "    - one\n"
      "    - key: v\n"
      "      other: w\n"
      "  same_indent_list:\n"
      "  - x\n"
      "  - - inner\n"
      "  flow: [a, 'b', \"c\"]\n"
      "  flow_map: {k: v}\n"
      "  empty_list: []\n"
      "  block: |\n"
      "    line one\n"
      "    line two\n"
      "after: 1\n",
      "t.yaml");
  const YamlNode* top = root.Get("top");
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->Get("plain")->scalar, "hello world");
  EXPECT_EQ(top->Get("quoted")->scalar, "a\nb \"q\" # not a comment");
  EXPECT_EQ(top->Get("single")->scalar, "it's");
  EXPECT_TRUE(top->Get("empty")->IsScalar());
  EXPECT_EQ(top->Get("empty")->scalar, "");
  EXPECT_EQ(top->Get("none")->kind, YamlNode::Kind::kNull);
  EXPECT_EQ(top->Get("nested")->Get("deeper")->scalar, "3");
  const YamlNode* list = top->Get("indented_list");
  ASSERT_EQ(list->list.size(), 2u);
  EXPECT_EQ(list->list[0].scalar, "one");
  EXPECT_EQ(list->list[1].Get("key")->scalar, "v");
  EXPECT_EQ(list->list[1].Get("other")->scalar, "w");
  const YamlNode* same = top->Get("same_indent_list");
  ASSERT_EQ(same->kind, YamlNode::Kind::kList);
  ASSERT_EQ(same->list.size(), 2u);
  EXPECT_EQ(same->list[1].list.at(0).scalar, "inner");
  ASSERT_EQ(top->Get("flow")->list.size(), 3u);
  EXPECT_EQ(top->Get("flow")->list[2].scalar, "c");
  EXPECT_EQ(top->Get("flow_map")->Get("k")->scalar, "v");
  EXPECT_EQ(top->Get("empty_list")->kind, YamlNode::Kind::kList);
  EXPECT_EQ(top->Get("block")->scalar, "line one\nline two\n");
  EXPECT_EQ(root.Get("after")->scalar, "1");
  EXPECT_EQ(root.Get("after")->line, 23);
}

TEST(SimpleYamlTest, ErrorsNameTheFileAndLine) {
  EXPECT_THAT(ErrorOf([] { ParseYaml("a: 1\n\tb: 2\n", "x.yaml"); }),
              HasSubstr("x.yaml: line 2: tab used for indentation"));
  EXPECT_THAT(ErrorOf([] { ParseYaml("a:\n  b: 1\n    c: 2\n", "y.yaml"); }),
              HasSubstr("y.yaml: line 3: unexpected indentation"));
  EXPECT_THAT(ErrorOf([] { ParseYaml("a: \"open\n", "z.yaml"); }),
              HasSubstr("z.yaml: line 1: double-quoted scalar not closed"));
  EXPECT_THAT(ErrorOf([] { ParseYaml("just text\n", "w.yaml"); }),
              HasSubstr("w.yaml: line 1: expected 'key: value'"));
}

TEST(SimpleYamlTest, DeepNestingIsAnErrorNotAStackOverflow) {
  // 30,000 levels of "- - - ..." (60 KB): each level recursed once, which overflowed the stack.
  std::string deep;
  for (int i = 0; i < 30000; ++i) deep += "- ";
  EXPECT_THAT(ErrorOf([&] { ParseYaml(deep + "x\n", "deep.yaml"); }),
              HasSubstr("deep.yaml: line 1: blocks nested more than 100 levels deep"));
  // 100 levels still parse, to the innermost scalar.
  std::string hundred;
  for (int i = 0; i < 100; ++i) hundred += "- ";
  const YamlNode root = ParseYaml(hundred + "x\n", "ok.yaml");
  const YamlNode* node = &root;
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(node->kind, YamlNode::Kind::kList) << i;
    ASSERT_EQ(node->list.size(), 1u);
    node = &node->list[0];
  }
  EXPECT_EQ(node->scalar, "x");
}

}  // namespace
}  // namespace nav
