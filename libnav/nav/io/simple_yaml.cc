#include "nav/io/simple_yaml.h"

#include <cstddef>

#include "nav/core/error.h"
#include "nav/core/strings.h"

namespace nav {
namespace {

// Blocks nested deeper than this are an error: parsing (and destroying) a node recurses once per
// level, so 30,000 levels of "- - - ..." in a 60 KB file would overflow the stack. Real documents
// (rosbag2's metadata.yaml) nest about 5 levels.
constexpr int kMaxDepth = 100;

struct Line {
  int indent = 0;
  std::string text;  // content after the indentation, comment and trailing spaces removed
  int number = 0;
};

// Removes a '#' comment that starts a token (outside quotes).
std::string StripComment(const std::string& s) {
  char quote = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quote != 0) {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
      return s.substr(0, i);
    }
  }
  return s;
}

// What ends a YAML line's content: spaces, tabs and the CR of a CRLF file.
constexpr std::string_view kLineEndSpaces = " \t\r";

// A token without the spaces and tabs before it and the spaces, tabs and CR after it.
std::string TrimToken(std::string_view s) {
  return std::string(TrimRight(TrimLeft(s), kLineEndSpaces));
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& name) : name_(name) {
    int number = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string_view::npos) end = text.size();
      ++number;
      std::string raw(text.substr(pos, end - pos));
      pos = end + 1;
      std::size_t indent = 0;
      while (indent < raw.size() && raw[indent] == ' ') ++indent;
      if (indent < raw.size() && raw[indent] == '\t') {
        throw FileErrorAtLine(name_, number, "tab used for indentation (YAML forbids it)");
      }
      std::string content(TrimRight(StripComment(raw.substr(indent)), kLineEndSpaces));
      if (content.empty() || content == "---" || content == "...") {
        if (end == text.size()) break;
        continue;
      }
      lines_.push_back({static_cast<int>(indent), content, number});
      if (end == text.size()) break;
    }
  }

  YamlNode Document() {
    if (lines_.empty()) return YamlNode{};
    YamlNode root = Block(lines_[0].indent);
    if (pos_ < lines_.size()) {
      throw FileErrorAtLine(name_, lines_[pos_].number, "unexpected indentation");
    }
    return root;
  }

 private:
  static bool IsListItem(const std::string& text) {
    return text == "-" || (text.size() >= 2 && text[0] == '-' && text[1] == ' ');
  }

  YamlNode Block(int indent) {
    if (IsListItem(lines_[pos_].text)) return List(indent);
    return Map(indent);
  }

  // Counts one level of nesting for the lifetime of a List or Map call.
  class Level {
   public:
    Level(Parser& parser, int number) : parser_(parser) {
      if (++parser_.depth_ > kMaxDepth) {
        throw FileErrorAtLine(
            parser_.name_, number,
            "blocks nested more than " + std::to_string(kMaxDepth) + " levels deep");
      }
    }
    ~Level() { --parser_.depth_; }
    Level(const Level&) = delete;
    Level& operator=(const Level&) = delete;

   private:
    Parser& parser_;
  };

  YamlNode List(int indent) {
    const Level level(*this, lines_[pos_].number);
    YamlNode node;
    node.kind = YamlNode::Kind::kList;
    node.line = lines_[pos_].number;
    while (pos_ < lines_.size() && lines_[pos_].indent == indent && IsListItem(lines_[pos_].text)) {
      Line& line = lines_[pos_];
      const std::string rest = line.text == "-" ? std::string() : TrimToken(line.text.substr(2));
      if (rest.empty()) {
        ++pos_;
        node.list.push_back(NestedOrNull(indent, line.number, /*same_indent_list=*/false));
        continue;
      }
      // "- key: value" opens a map whose keys sit at the column of "key" ("- - x" a list): re-read
      // the rest of the line as a line of its own at that column.
      const int column =
          indent + static_cast<int>(line.text.size() - TrimToken(line.text.substr(1)).size());
      if (LooksLikeKey(rest) || IsListItem(rest)) {
        line.indent = column;
        line.text = rest;
        node.list.push_back(Block(column));
      } else {
        ++pos_;
        node.list.push_back(Scalar(rest, line.number));
      }
    }
    return node;
  }

  YamlNode Map(int indent) {
    const Level level(*this, lines_[pos_].number);
    YamlNode node;
    node.kind = YamlNode::Kind::kMap;
    node.line = lines_[pos_].number;
    while (pos_ < lines_.size() && lines_[pos_].indent == indent &&
           !IsListItem(lines_[pos_].text)) {
      const Line line = lines_[pos_];
      const std::size_t colon = KeyColon(line.text);
      if (colon == std::string::npos) {
        throw FileErrorAtLine(name_, line.number,
                              "expected 'key: value', found '" + line.text + "'");
      }
      std::string key = Unquote(TrimToken(line.text.substr(0, colon)), line.number);
      const std::string value = TrimToken(line.text.substr(colon + 1));
      ++pos_;
      YamlNode child;
      if (value.empty()) {
        child = NestedOrNull(indent, line.number, /*same_indent_list=*/true);
      } else if (value == "|" || value == "|-" || value == ">" || value == ">-") {
        child = BlockScalar(indent, value, line.number);
      } else {
        child = Scalar(value, line.number);
      }
      node.map.emplace_back(std::move(key), std::move(child));
    }
    if (pos_ < lines_.size() && lines_[pos_].indent > indent) {
      throw FileErrorAtLine(name_, lines_[pos_].number, "unexpected indentation");
    }
    return node;
  }

  // The value of a key or list item with nothing after it: a more-indented block, a list at the
  // same indentation after a map key (YAML allows "key:\n- a"), or null.
  YamlNode NestedOrNull(int indent, int number, bool same_indent_list) {
    if (pos_ < lines_.size()) {
      const Line& next = lines_[pos_];
      if (next.indent > indent) return Block(next.indent);
      if (same_indent_list && next.indent == indent && IsListItem(next.text)) return List(indent);
    }
    YamlNode null;
    null.line = number;
    return null;
  }

  YamlNode BlockScalar(int indent, const std::string& style, int number) {
    YamlNode node;
    node.kind = YamlNode::Kind::kScalar;
    node.line = number;
    std::string text;
    while (pos_ < lines_.size() && lines_[pos_].indent > indent) {
      if (!text.empty()) text += style[0] == '|' ? '\n' : ' ';
      text += lines_[pos_].text;
      ++pos_;
    }
    if (style.size() == 1) text += '\n';
    node.scalar = text;
    return node;
  }

  static bool LooksLikeKey(const std::string& text) { return KeyColon(text) != std::string::npos; }

  // Position of the ':' ending a key (followed by a space or the end), outside quotes and flow
  // collections; npos when the text is not "key: ...".
  static std::size_t KeyColon(const std::string& text) {
    if (text.empty() || text[0] == '[' || text[0] == '{') return std::string::npos;
    char quote = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (quote != 0) {
        if (c == '\\' && quote == '"') {
          ++i;
        } else if (c == quote) {
          quote = 0;
        }
        continue;
      }
      if ((c == '"' || c == '\'') && i == 0) {
        quote = c;
      } else if (c == ':' && (i + 1 == text.size() || text[i + 1] == ' ')) {
        return i;
      }
    }
    return std::string::npos;
  }

  YamlNode Scalar(const std::string& value, int number) {
    YamlNode node;
    node.line = number;
    if (value == "~" || value == "null" || value == "Null" || value == "NULL") return node;
    if (value.front() == '[' || value.front() == '{') return Flow(value, number);
    node.kind = YamlNode::Kind::kScalar;
    node.scalar = Unquote(value, number);
    return node;
  }

  // One-line flow collections: [] {} [a, "b", c]. Nested flow collections are not supported.
  YamlNode Flow(const std::string& value, int number) {
    const char close = value.front() == '[' ? ']' : '}';
    if (value.back() != close) {
      throw FileErrorAtLine(name_, number, "flow collection not closed on its line");
    }
    YamlNode node;
    node.line = number;
    node.kind = close == ']' ? YamlNode::Kind::kList : YamlNode::Kind::kMap;
    const std::string inner = TrimToken(std::string_view(value).substr(1, value.size() - 2));
    if (inner.empty()) return node;
    std::size_t start = 0;
    char quote = 0;
    for (std::size_t i = 0; i <= inner.size(); ++i) {
      const char c = i < inner.size() ? inner[i] : ',';
      if (quote != 0) {
        if (c == quote) quote = 0;
        continue;
      }
      if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '[' || c == '{') {
        throw FileErrorAtLine(name_, number, "nested flow collections are not supported");
      } else if (c == ',') {
        const std::string item = TrimToken(std::string_view(inner).substr(start, i - start));
        start = i + 1;
        if (node.kind == YamlNode::Kind::kList) {
          node.list.push_back(Scalar(item, number));
        } else {
          const std::size_t colon = KeyColon(item);
          if (colon == std::string::npos) {
            throw FileErrorAtLine(name_, number, "expected 'key: value' in flow map");
          }
          node.map.emplace_back(Unquote(TrimToken(item.substr(0, colon)), number),
                                Scalar(TrimToken(item.substr(colon + 1)), number));
        }
      }
    }
    return node;
  }

  std::string Unquote(const std::string& value, int number) const {
    if (value.size() >= 2 && value.front() == '\'' && value.back() == '\'') {
      std::string out;
      for (std::size_t i = 1; i + 1 < value.size(); ++i) {
        out += value[i];
        if (value[i] == '\'' && value[i + 1] == '\'') ++i;  // '' is an escaped quote
      }
      return out;
    }
    if (value.empty() || value.front() != '"') return value;
    if (value.size() < 2 || value.back() != '"') {
      throw FileErrorAtLine(name_, number, "double-quoted scalar not closed on its line");
    }
    std::string out;
    for (std::size_t i = 1; i + 1 < value.size(); ++i) {
      char c = value[i];
      if (c == '\\' && i + 2 < value.size()) {
        c = value[++i];
        switch (c) {
          case 'n':
            out += '\n';
            break;
          case 't':
            out += '\t';
            break;
          case 'r':
            out += '\r';
            break;
          case '0':
            out += '\0';
            break;
          default:
            out += c;
            break;  // \" \\ \/ and anything else: the character itself
        }
      } else {
        out += c;
      }
    }
    return out;
  }

  const std::string& name_;
  std::vector<Line> lines_;
  std::size_t pos_ = 0;
  int depth_ = 0;  // List/Map calls active (Level)
};

}  // namespace

const YamlNode* YamlNode::Get(std::string_view key) const {
  if (kind != Kind::kMap) return nullptr;
  for (const auto& [k, v] : map) {
    if (k == key) return &v;
  }
  return nullptr;
}

YamlNode ParseYaml(std::string_view text, const std::string& name) {
  return Parser(text, name).Document();
}

}  // namespace nav
