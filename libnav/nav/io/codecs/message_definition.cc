#include "nav/io/codecs/message_definition.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/codecs/checksums.h"

namespace nav {
namespace {

constexpr std::uint32_t kMaxArrayLength = 0x7fffffff;
// Message types nested deeper than this are rejected by CheckComplete (the CDR codec allows as
// many levels).
constexpr std::size_t kMaxTypeNesting = 64;

struct BuiltIn {
  std::string_view name;
  RosPrimitive primitive;
};

// ROS1: byte is int8 and char is uint8 (genmsg); ROS2: both are uint8 (octet / unsigned char).
RosPrimitive BuiltInPrimitive(std::string_view name, RosDialect dialect, bool* found) {
  static constexpr BuiltIn kCommon[] = {
      {"bool", RosPrimitive::kBool},       {"int8", RosPrimitive::kInt8},
      {"uint8", RosPrimitive::kUint8},     {"int16", RosPrimitive::kInt16},
      {"uint16", RosPrimitive::kUint16},   {"int32", RosPrimitive::kInt32},
      {"uint32", RosPrimitive::kUint32},   {"int64", RosPrimitive::kInt64},
      {"uint64", RosPrimitive::kUint64},   {"float32", RosPrimitive::kFloat32},
      {"float64", RosPrimitive::kFloat64}, {"string", RosPrimitive::kString},
      {"char", RosPrimitive::kUint8},
  };
  *found = true;
  for (const BuiltIn& built_in : kCommon) {
    if (built_in.name == name) return built_in.primitive;
  }
  if (dialect == RosDialect::kRos1) {
    if (name == "byte") return RosPrimitive::kInt8;
    if (name == "time") return RosPrimitive::kTime;
    if (name == "duration") return RosPrimitive::kDuration;
  } else {
    if (name == "byte") return RosPrimitive::kUint8;
    if (name == "wstring") return RosPrimitive::kWString;
  }
  *found = false;
  return RosPrimitive::kMessage;
}

bool IsIdentifier(std::string_view text) {
  if (text.empty() || !std::isalpha(static_cast<unsigned char>(text[0]))) return false;
  return std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

// The line without its comment. ROS2 default values may hold '#' inside quotes.
std::string_view StripComment(std::string_view line, RosDialect dialect) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (dialect == RosDialect::kRos2 && (c == '"' || c == '\'')) {
      if (quote == 0) {
        quote = c;
      } else if (quote == c) {
        quote = 0;
      }
    } else if (c == '#' && quote == 0) {
      return line.substr(0, i);
    }
  }
  return line;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    std::string_view line =
        text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return lines;
}

bool ParseLength(std::string_view digits, std::uint32_t* value) {
  if (digits.empty() || digits.size() > 10) return false;
  std::uint64_t result = 0;
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    result = result * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (result > kMaxArrayLength) return false;
  *value = static_cast<std::uint32_t>(result);
  return true;
}

// Parses a numeric or boolean constant value loosely enough for every ROS spelling.
bool IsValidConstantValue(RosPrimitive primitive, std::string_view value) {
  if (value.empty()) return false;
  if (primitive == RosPrimitive::kString || primitive == RosPrimitive::kWString) return true;
  if (primitive == RosPrimitive::kBool) {
    return value == "True" || value == "False" || value == "true" || value == "false" ||
           value == "0" || value == "1";
  }
  const std::string copy(value);
  char* end = nullptr;
  std::strtod(copy.c_str(), &end);
  return end == copy.c_str() + copy.size();
}

class SpecParser {
 public:
  SpecParser(std::string_view full_name, RosDialect dialect, std::string_view source,
             int first_line)
      : dialect_(dialect), source_(source), first_line_(first_line) {
    spec_.full_name = NormaliseRosTypeName(full_name);
  }

  MessageSpec Parse(std::string_view text) {
    spec_.text = std::string(text);
    const std::vector<std::string_view> lines = SplitLines(text);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      line_number_ = first_line_ + static_cast<int>(i);
      ParseLine(lines[i]);
    }
    return std::move(spec_);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw FileErrorAtLine(std::string(source_), static_cast<std::uint64_t>(line_number_),
                          "in " + spec_.full_name + ": " + what);
  }

  void ParseLine(std::string_view line) {
    const std::string_view clean = Trim(StripComment(line, dialect_), kWhitespace);
    if (clean.empty()) return;
    std::size_t type_end = 0;
    while (type_end < clean.size() && !std::isspace(static_cast<unsigned char>(clean[type_end]))) {
      ++type_end;
    }
    const std::string_view type_token = clean.substr(0, type_end);
    const std::string_view rest = Trim(clean.substr(type_end), kWhitespace);
    if (rest.empty()) Fail("expected 'TYPE NAME', found only '" + std::string(clean) + "'");
    std::size_t name_end = 0;
    while (name_end < rest.size() &&
           (std::isalnum(static_cast<unsigned char>(rest[name_end])) || rest[name_end] == '_')) {
      ++name_end;
    }
    const std::string_view after_name = Trim(rest.substr(name_end), kWhitespace);
    if (!after_name.empty() && after_name.front() == '=') {
      ParseConstant(type_token, rest.substr(0, name_end), line);
    } else {
      ParseField(type_token, rest.substr(0, name_end), after_name);
    }
  }

  void ParseConstant(std::string_view type_token, std::string_view name, std::string_view line) {
    ConstantSpec constant;
    constant.name = std::string(name);
    constant.type_text = std::string(type_token);
    if (!IsIdentifier(name)) Fail("bad constant name '" + constant.name + "'");
    bool built_in = false;
    constant.primitive = BuiltInPrimitive(type_token, dialect_, &built_in);
    if (!built_in || constant.primitive == RosPrimitive::kTime ||
        constant.primitive == RosPrimitive::kDuration) {
      Fail("constant " + constant.name + " has type '" + constant.type_text +
           "'; constants must be numbers, bool or strings");
    }
    // Strings take everything right of '=' (comments included, as genmsg does).
    const std::string_view source_line =
        constant.primitive == RosPrimitive::kString ? line : StripComment(line, dialect_);
    constant.value_text =
        std::string(Trim(source_line.substr(source_line.find('=') + 1), kWhitespace));
    if (!IsValidConstantValue(constant.primitive, constant.value_text)) {
      Fail("constant " + constant.name + " has value '" + constant.value_text +
           "', which is not a valid " + constant.type_text);
    }
    for (const ConstantSpec& existing : spec_.constants) {
      if (existing.name == constant.name) Fail("constant " + constant.name + " defined twice");
    }
    spec_.constants.push_back(std::move(constant));
  }

  void ParseField(std::string_view type_token, std::string_view name, std::string_view extra) {
    FieldSpec field;
    field.name = std::string(name);
    field.line = line_number_;
    if (!IsIdentifier(name)) {
      Fail("bad field name in '" + std::string(type_token) + " " + std::string(name) +
           std::string(extra) + "' (expected TYPE NAME)");
    }
    if (!extra.empty()) {
      if (dialect_ == RosDialect::kRos1) {
        Fail("unexpected '" + std::string(extra) + "' after field " + field.name +
             " (ROS1 fields are 'TYPE NAME'; default values are ROS2)");
      }
      field.default_value = std::string(extra);
    }
    ParseType(type_token, &field);
    for (const FieldSpec& existing : spec_.fields) {
      if (existing.name == field.name) Fail("field " + field.name + " defined twice");
    }
    spec_.fields.push_back(std::move(field));
  }

  void ParseType(std::string_view token, FieldSpec* field) {
    std::string_view base = token;
    const std::size_t bracket = token.find('[');
    if (bracket != std::string_view::npos) {
      if (token.back() != ']') Fail("bad array type '" + std::string(token) + "'");
      base = token.substr(0, bracket);
      std::string_view inside = token.substr(bracket + 1, token.size() - bracket - 2);
      if (inside.empty()) {
        field->array = RosArrayKind::kVariable;
      } else if (inside.substr(0, 2) == "<=") {
        if (dialect_ == RosDialect::kRos1) {
          Fail("bounded array '" + std::string(token) + "' is ROS2 syntax, not ROS1");
        }
        field->array = RosArrayKind::kBounded;
        if (!ParseLength(inside.substr(2), &field->array_size)) {
          Fail("bad array bound in '" + std::string(token) + "'");
        }
      } else {
        field->array = RosArrayKind::kFixed;
        if (!ParseLength(inside, &field->array_size)) {
          Fail("bad array length in '" + std::string(token) + "'");
        }
      }
    }
    const std::size_t bound = base.find("<=");
    if (bound != std::string_view::npos) {
      const std::string_view string_type = base.substr(0, bound);
      if (dialect_ == RosDialect::kRos1 || (string_type != "string" && string_type != "wstring")) {
        Fail("bounded type '" + std::string(base) + "' is only valid as ROS2 string<=N");
      }
      if (!ParseLength(base.substr(bound + 2), &field->string_bound) || field->string_bound == 0) {
        Fail("bad string bound in '" + std::string(base) + "'");
      }
      base = string_type;
    }
    if (base.empty()) Fail("missing type before '" + std::string(token) + "'");
    field->type_text = std::string(base);
    bool built_in = false;
    field->primitive = BuiltInPrimitive(base, dialect_, &built_in);
    if (built_in) return;
    if (dialect_ == RosDialect::kRos2 && (base == "time" || base == "duration")) {
      Fail("'" + std::string(base) + "' is a ROS1 built-in; ROS2 uses builtin_interfaces/" +
           (base == "time" ? "Time" : "Duration"));
    }
    if (dialect_ == RosDialect::kRos1 && base == "wstring") Fail("wstring is ROS2-only");
    field->message_type = ResolveMessageType(base);
  }

  std::string ResolveMessageType(std::string_view base) const {
    if (base.find('/') != std::string_view::npos) {
      const std::string name = NormaliseRosTypeName(base);
      const std::size_t slash = name.find('/');
      if (name.find('/', slash + 1) != std::string::npos ||
          !IsIdentifier(std::string_view(name).substr(0, slash)) ||
          !IsIdentifier(std::string_view(name).substr(slash + 1))) {
        Fail("bad type name '" + std::string(base) + "' (expected pkg/Type)");
      }
      return name;
    }
    if (!IsIdentifier(base)) Fail("bad type name '" + std::string(base) + "'");
    if (dialect_ == RosDialect::kRos1 && base == "Header") return "std_msgs/Header";
    const std::string package = spec_.package();
    if (package.empty()) {
      Fail("type '" + std::string(base) + "' has no package and " + spec_.full_name +
           " has none to resolve it in");
    }
    return package + "/" + std::string(base);
  }

  RosDialect dialect_;
  std::string_view source_;
  int first_line_;
  int line_number_ = 0;
  MessageSpec spec_;
};

bool IsSeparatorLine(std::string_view line) {
  line = Trim(line, kWhitespace);
  return line.size() >= 3 && std::all_of(line.begin(), line.end(), [](char c) { return c == '='; });
}

std::string ArraySuffix(const FieldSpec& field) {
  switch (field.array) {
    case RosArrayKind::kNone:
      return "";
    case RosArrayKind::kFixed:
      return "[" + std::to_string(field.array_size) + "]";
    case RosArrayKind::kBounded:
      return "[<=" + std::to_string(field.array_size) + "]";
    case RosArrayKind::kVariable:
      return "[]";
  }
  return "";
}

MessageSpec MakeSpec(std::string_view name, std::string_view text, RosDialect dialect) {
  return ParseMessageSpec(name, text, dialect, "built-in definition of " + std::string(name));
}

}  // namespace

std::size_t RosPrimitiveSize(RosPrimitive primitive) {
  switch (primitive) {
    case RosPrimitive::kBool:
    case RosPrimitive::kInt8:
    case RosPrimitive::kUint8:
      return 1;
    case RosPrimitive::kInt16:
    case RosPrimitive::kUint16:
      return 2;
    case RosPrimitive::kInt32:
    case RosPrimitive::kUint32:
    case RosPrimitive::kFloat32:
      return 4;
    case RosPrimitive::kInt64:
    case RosPrimitive::kUint64:
    case RosPrimitive::kFloat64:
    case RosPrimitive::kTime:
    case RosPrimitive::kDuration:
      return 8;
    case RosPrimitive::kString:
    case RosPrimitive::kWString:
    case RosPrimitive::kMessage:
      return 0;
  }
  return 0;
}

bool IsRosNumeric(RosPrimitive primitive) {
  return static_cast<int>(primitive) <= static_cast<int>(RosPrimitive::kFloat64);
}

std::string MessageSpec::package() const {
  const std::size_t slash = full_name.find('/');
  return slash == std::string::npos ? std::string() : full_name.substr(0, slash);
}

std::string NormaliseRosTypeName(std::string_view name) {
  std::string result(Trim(name, kWhitespace));
  const std::size_t first = result.find('/');
  if (first != std::string::npos) {
    const std::size_t second = result.find('/', first + 1);
    if (second != std::string::npos && result.compare(first + 1, second - first - 1, "msg") == 0) {
      result.erase(first, second - first);
    }
  }
  return result;
}

MessageSpec ParseMessageSpec(std::string_view full_name, std::string_view text, RosDialect dialect,
                             std::string_view source, int first_line) {
  return SpecParser(full_name, dialect, source, first_line).Parse(text);
}

MessageRegistry::MessageRegistry(RosDialect dialect) : dialect_(dialect) {
  if (dialect_ == RosDialect::kRos2) {
    Add(MakeSpec("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n", dialect_));
    Add(MakeSpec("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n", dialect_));
  }
}

void MessageRegistry::Add(MessageSpec spec) {
  std::string name = spec.full_name;
  specs_[name] = std::move(spec);
}

const MessageSpec& MessageRegistry::AddDefinition(std::string_view full_name, std::string_view text,
                                                  std::string_view source) {
  MessageSpec spec = ParseMessageSpec(full_name, text, dialect_, source);
  const std::string name = spec.full_name;
  Add(std::move(spec));
  return specs_.find(name)->second;
}

const MessageSpec& MessageRegistry::AddConnectionDefinition(std::string_view full_name,
                                                            std::string_view text,
                                                            std::string_view source) {
  // Sections: [main text] (=== line, "MSG: pkg/Type" line, [text])*. A section's text is what
  // lies between its header and the next separator line, less the newline the writer added.
  struct Section {
    std::string name;
    std::size_t begin = 0;
    std::size_t end = 0;
    int first_line = 1;
  };
  std::vector<Section> sections;
  sections.push_back({NormaliseRosTypeName(full_name), 0, text.size(), 1});
  std::size_t position = 0;
  int line_number = 1;
  bool expect_msg_line = false;
  while (position < text.size()) {
    std::size_t end = text.find('\n', position);
    const std::size_t next = end == std::string_view::npos ? text.size() : end + 1;
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(position, end - position);
    if (expect_msg_line) {
      const std::string_view trimmed = Trim(line, kWhitespace);
      if (!trimmed.empty()) {
        if (trimmed.substr(0, 4) != "MSG:") {
          throw FileErrorAtLine(std::string(source), static_cast<std::uint64_t>(line_number),
                                "in the definition of " + sections.front().name +
                                    ": expected 'MSG: pkg/Type' after a line of '=', found '" +
                                    std::string(trimmed) + "'");
        }
        sections.push_back({NormaliseRosTypeName(Trim(trimmed.substr(4), kWhitespace)), next,
                            text.size(), line_number + 1});
        expect_msg_line = false;
      }
    } else if (IsSeparatorLine(line)) {
      std::size_t section_end = position;
      if (section_end > sections.back().begin && text[section_end - 1] == '\n') --section_end;
      sections.back().end = std::max(sections.back().begin, section_end);
      expect_msg_line = true;
    }
    position = next;
    ++line_number;
  }
  if (expect_msg_line) {
    throw FileErrorAtLine(std::string(source), static_cast<std::uint64_t>(line_number),
                          "in the definition of " + sections.front().name +
                              ": the text ends after a line of '=' (expected 'MSG: pkg/Type')");
  }
  for (const Section& section : sections) {
    Add(ParseMessageSpec(section.name, text.substr(section.begin, section.end - section.begin),
                         dialect_, source, section.first_line));
  }
  return specs_.find(sections.front().name)->second;
}

const MessageSpec& MessageRegistry::LoadFromPaths(std::string_view full_name,
                                                  const std::vector<std::string>& msg_paths) {
  const std::string root = NormaliseRosTypeName(full_name);
  std::vector<std::string> pending = {root};
  std::vector<std::string> visited;
  while (!pending.empty()) {
    const std::string name = pending.back();
    pending.pop_back();
    if (std::find(visited.begin(), visited.end(), name) != visited.end()) continue;
    visited.push_back(name);
    if (Find(name) == nullptr) LoadFile(name, msg_paths);
    for (const FieldSpec& field : Get(name).fields) {
      if (field.primitive == RosPrimitive::kMessage) pending.push_back(field.message_type);
    }
  }
  CheckComplete(root);
  return Get(root);
}

void MessageRegistry::LoadFile(const std::string& name, const std::vector<std::string>& msg_paths) {
  const std::size_t slash = name.find('/');
  if (slash == std::string::npos) {
    throw Error("message type '" + name + "' has no package: cannot look for its .msg file");
  }
  const std::string package = name.substr(0, slash);
  const std::string type = name.substr(slash + 1);
  std::string found;
  std::string looked;
  for (const std::string& dir : msg_paths) {
    for (const std::filesystem::path& candidate :
         {std::filesystem::path(dir) / package / "msg" / (type + ".msg"),
          std::filesystem::path(dir) / "share" / package / "msg" / (type + ".msg")}) {
      std::error_code error;
      if (found.empty() && std::filesystem::is_regular_file(candidate, error)) {
        found = candidate.string();
      }
      AppendToList(looked, candidate.string());
    }
  }
  if (found.empty()) {
    throw Error("message type " + name + " is not defined and no " + package + "/msg/" + type +
                ".msg was found" +
                (looked.empty() ? std::string(" (no .msg search folders given)")
                                : " (looked for " + looked + ")") +
                ": add a folder holding " + package + "/msg/" + type +
                ".msg to the .msg search folders (msg_paths)");
  }
  std::ifstream file(found, std::ios::binary);
  std::ostringstream contents;
  contents << file.rdbuf();
  if (!file) throw FileError(found, "cannot read");
  Add(ParseMessageSpec(name, contents.str(), dialect_, found));
}

const MessageSpec* MessageRegistry::Find(std::string_view full_name) const {
  auto it = specs_.find(full_name);
  if (it == specs_.end()) it = specs_.find(NormaliseRosTypeName(full_name));
  return it == specs_.end() ? nullptr : &it->second;
}

const MessageSpec& MessageRegistry::Get(std::string_view full_name) const {
  if (const MessageSpec* spec = Find(full_name)) return *spec;
  const std::string name = NormaliseRosTypeName(full_name);
  const std::size_t slash = name.find('/');
  const std::string file = slash == std::string::npos
                               ? name + ".msg"
                               : name.substr(0, slash) + "/msg/" + name.substr(slash + 1) + ".msg";
  throw Error("message type " + name + " is not defined: add a folder holding " + file +
              " to the .msg search folders (msg_paths)");
}

// Depth-first over the message fields; `visiting` is the current path (a type on it again is a
// recursive definition), `complete` the types already checked (each is walked once, so a type
// using the next one twice, 30 levels deep, is not 2^30 walks).
void MessageRegistry::CheckCompleteFrom(const std::string& full_name, const std::string& needed_by,
                                        std::vector<std::string>& visiting,
                                        std::vector<std::string>& complete) const {
  if (std::find(complete.begin(), complete.end(), full_name) != complete.end()) return;
  const MessageSpec* spec = Find(full_name);
  if (spec == nullptr) {
    try {
      Get(full_name);
    } catch (const Error& error) {
      throw Error(needed_by.empty() ? std::string(error.what())
                                    : needed_by + " needs " + std::string(error.what()));
    }
  }
  if (std::find(visiting.begin(), visiting.end(), full_name) != visiting.end()) {
    throw Error("message type " + full_name + " contains itself (recursive definition)");
  }
  // The decoders and the MD5 recurse once per level: a chain of thousands of types (a damaged
  // or hostile definition) would overflow the stack.
  if (visiting.size() >= kMaxTypeNesting) {
    throw Error("message type " + visiting.front() + " nests message types more than " +
                std::to_string(kMaxTypeNesting) + " levels deep (at " + full_name + ")");
  }
  visiting.push_back(full_name);
  for (const FieldSpec& field : spec->fields) {
    if (field.primitive == RosPrimitive::kMessage) {
      CheckCompleteFrom(
          field.message_type,
          spec->full_name + " (field " + field.name + ", line " + std::to_string(field.line) + ")",
          visiting, complete);
    }
  }
  visiting.pop_back();
  complete.push_back(full_name);
}

void MessageRegistry::CheckComplete(std::string_view full_name) const {
  std::vector<std::string> visiting;
  std::vector<std::string> complete;
  CheckCompleteFrom(NormaliseRosTypeName(full_name), "", visiting, complete);
}

std::vector<std::string> MessageRegistry::Dependencies(std::string_view full_name) const {
  CheckComplete(full_name);
  std::vector<std::string> ordered;
  // Pre-order depth-first walk: a type is listed when first used, then its own dependencies.
  struct Frame {
    const MessageSpec* spec;
    std::size_t next_field;
  };
  std::vector<Frame> stack = {{&Get(full_name), 0}};
  while (!stack.empty()) {
    Frame& frame = stack.back();
    if (frame.next_field == frame.spec->fields.size()) {
      stack.pop_back();
      continue;
    }
    const FieldSpec& field = frame.spec->fields[frame.next_field++];
    if (field.primitive != RosPrimitive::kMessage) continue;
    if (std::find(ordered.begin(), ordered.end(), field.message_type) != ordered.end()) continue;
    ordered.push_back(field.message_type);
    stack.push_back({&Get(field.message_type), 0});
  }
  return ordered;
}

std::string MessageRegistry::Ros1FullDefinition(std::string_view full_name) const {
  // genmsg's layout: text '\n' then per dependency: 80 '=' '\n' "MSG: name" '\n' text '\n', with
  // the final '\n' removed.
  const MessageSpec& spec = Get(full_name);
  std::string text = spec.text + "\n";
  for (const std::string& dependency : Dependencies(full_name)) {
    text += std::string(80, '=') + "\nMSG: " + dependency + "\n" + Get(dependency).text + "\n";
  }
  text.pop_back();
  return text;
}

std::string MessageRegistry::Ros1Md5Text(const MessageSpec& spec,
                                         std::map<std::string, std::string>& memo) const {
  std::string text;
  for (const ConstantSpec& constant : spec.constants) {
    text += constant.type_text + " " + constant.name + "=" + constant.value_text + "\n";
  }
  for (const FieldSpec& field : spec.fields) {
    if (field.primitive == RosPrimitive::kMessage) {
      auto it = memo.find(field.message_type);
      if (it == memo.end()) {
        const std::string md5 = Md5Hex(Ros1Md5Text(Get(field.message_type), memo));
        it = memo.emplace(field.message_type, md5).first;
      }
      text += it->second + " " + field.name + "\n";
    } else {
      text += field.type_text + ArraySuffix(field) + " " + field.name + "\n";
    }
  }
  if (!text.empty()) text.pop_back();
  return text;
}

std::string MessageRegistry::Ros1Md5(std::string_view full_name) const {
  CheckComplete(full_name);
  std::map<std::string, std::string> memo;
  return Md5Hex(Ros1Md5Text(Get(full_name), memo));
}

}  // namespace nav
