// A small YAML reader for the block-style documents tools such as rosbag2 write
// (metadata.yaml): nested maps, lists ("- " items, also at the parent key's indentation), plain,
// single- and double-quoted scalars, empty flow collections ([] / {}), simple one-line flow lists
// ([a, b]), "~"/null and '#' comments. Anchors, tags, multi-document streams and multi-line flow
// collections are not supported (an error names the line). Not a general YAML parser.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace nav {

struct YamlNode {
  enum class Kind { kNull, kScalar, kMap, kList };
  Kind kind = Kind::kNull;
  std::string scalar;                                 // kScalar (quotes removed, escapes applied)
  std::vector<std::pair<std::string, YamlNode>> map;  // kMap, in file order
  std::vector<YamlNode> list;                         // kList
  int line = 0;                                       // 1-based line where the node starts

  // Map lookup; nullptr when absent or when this is not a map.
  const YamlNode* Get(std::string_view key) const;
  bool IsScalar() const { return kind == Kind::kScalar; }
};

// Parses `text`; throws nav::Error "<name>: line N: ..." on what it cannot read.
YamlNode ParseYaml(std::string_view text, const std::string& name);

}  // namespace nav
