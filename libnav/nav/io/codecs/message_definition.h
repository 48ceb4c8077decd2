// ROS message definitions (.msg text) in both dialects, parsed into specs that decoders compile.
//
//   MessageRegistry registry(RosDialect::kRos1);
//   registry.AddConnectionDefinition("lab4_driver/Vectornav", text, "drive.bag: connection 0");
//   const MessageSpec& spec = registry.Get("lab4_driver/Vectornav");
//   std::string md5 = registry.Ros1Md5("lab4_driver/Vectornav");
//
// ROS1: built-ins bool, int8..uint64, float32, float64, string, time, duration, byte (= int8),
// char (= uint8); `Header` means std_msgs/Header; nested `pkg/Type`; an unqualified type names a
// type of the same package; fixed `T[N]` and variable `T[]` arrays; constants `int32 X=1`; `#`
// comments. A bag connection's definition is the type's text followed by each dependency, each
// introduced by a line of `=` and a line `MSG: pkg/Type`.
// ROS2: the same plus `wstring`, bounded strings `string<=N`, bounded arrays `T[<=N]`, default
// values (`float64 x 0.0`), names `pkg/msg/Type` (normalised to `pkg/Type`), byte and char as
// uint8, and `builtin_interfaces/Time` / `Duration` always known (int32 sec, uint32 nanosec).
//
// Type names are kept normalised: "pkg/Type". Errors are nav::Error naming the source, the line
// and the type; a missing dependency says which .msg file would provide it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace nav {

enum class RosDialect { kRos1, kRos2 };

// What a field holds on the wire. kMessage is a nested message (FieldSpec::message_type).
enum class RosPrimitive : std::uint8_t {
  kBool,
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kInt64,
  kUint64,
  kFloat32,
  kFloat64,
  kString,
  kWString,   // ROS2 only
  kTime,      // ROS1 only: uint32 secs, uint32 nsecs
  kDuration,  // ROS1 only: int32 secs, int32 nsecs
  kMessage,
};

// Size in bytes of a fixed-size primitive; 0 for strings and messages, 8 for time/duration.
std::size_t RosPrimitiveSize(RosPrimitive primitive);
bool IsRosNumeric(RosPrimitive primitive);  // bool .. float64

enum class RosArrayKind : std::uint8_t { kNone, kFixed, kBounded, kVariable };

struct FieldSpec {
  std::string name;
  std::string type_text;  // the base type as written, e.g. "float64", "Header", "uint8" (no [])
  RosPrimitive primitive = RosPrimitive::kFloat64;
  std::string message_type;  // kMessage: the resolved, normalised name ("std_msgs/Header")
  RosArrayKind array = RosArrayKind::kNone;
  std::uint32_t array_size = 0;    // kFixed: the length; kBounded: the bound
  std::uint32_t string_bound = 0;  // ROS2 `string<=N`: N; 0 = unbounded
  std::string default_value;       // ROS2 default value text, "" when none
  int line = 0;                    // line of the definition it came from (1-based)

  bool is_array() const { return array != RosArrayKind::kNone; }
};

struct ConstantSpec {
  std::string name;
  std::string type_text;  // "int32", "string", ...
  RosPrimitive primitive = RosPrimitive::kInt32;
  std::string value_text;  // as written (trimmed; strings keep everything after '=')
};

struct MessageSpec {
  std::string full_name;  // "pkg/Type"
  std::vector<FieldSpec> fields;
  std::vector<ConstantSpec> constants;
  std::string text;  // the definition text of this type alone (what MSG: sections hold)

  std::string package() const;  // "pkg"
};

// "pkg/msg/Type" -> "pkg/Type"; other names unchanged.
std::string NormaliseRosTypeName(std::string_view name);

// Parses the text of one type. `full_name` is "pkg/Type" (or "pkg/msg/Type"); `source` names
// where the text came from in errors; `first_line` is the line number of the text's first line
// within that source. Throws nav::Error ("SOURCE: line N: in pkg/Type: WHAT").
MessageSpec ParseMessageSpec(std::string_view full_name, std::string_view text, RosDialect dialect,
                             std::string_view source, int first_line = 1);

// Parsed specs by normalised name, with name resolution and ROS1 text/MD5 rendering.
class MessageRegistry {
 public:
  explicit MessageRegistry(RosDialect dialect = RosDialect::kRos1);

  RosDialect dialect() const { return dialect_; }

  // Adds (or replaces) one parsed type.
  void Add(MessageSpec spec);
  // Parses `text` as the definition of `full_name` and adds it.
  const MessageSpec& AddDefinition(std::string_view full_name, std::string_view text,
                                   std::string_view source);
  // Parses a concatenated definition (main text, then `===...` / `MSG: pkg/Type` sections) and
  // adds every type in it. Returns the main type.
  const MessageSpec& AddConnectionDefinition(std::string_view full_name, std::string_view text,
                                             std::string_view source);
  // Loads `full_name` and, recursively, every type it needs that is not yet known from .msg files
  // under `msg_paths` (<dir>/<pkg>/msg/<Type>.msg or <dir>/share/<pkg>/msg/<Type>.msg).
  const MessageSpec& LoadFromPaths(std::string_view full_name,
                                   const std::vector<std::string>& msg_paths);

  const MessageSpec* Find(std::string_view full_name) const;
  // Throws nav::Error naming the type and how to provide it when unknown.
  const MessageSpec& Get(std::string_view full_name) const;
  // Throws unless `full_name` and every type it needs (recursively) are known.
  void CheckComplete(std::string_view full_name) const;
  // Every type `full_name` needs, depth-first in order of first use (the ROS1 MSG: order).
  std::vector<std::string> Dependencies(std::string_view full_name) const;

  // The concatenated ROS1 connection definition: the type's text, then each dependency.
  std::string Ros1FullDefinition(std::string_view full_name) const;
  // The ROS1 MD5 sum (genmsg rules: constants, then fields; nested types by their MD5).
  std::string Ros1Md5(std::string_view full_name) const;

 private:
  void LoadFile(const std::string& name, const std::vector<std::string>& msg_paths);
  std::string Ros1Md5Text(const MessageSpec& spec, std::map<std::string, std::string>& memo) const;
  void CheckCompleteFrom(const std::string& full_name, const std::string& needed_by,
                         std::vector<std::string>& visiting,
                         std::vector<std::string>& complete) const;

  RosDialect dialect_;
  std::map<std::string, MessageSpec, std::less<>> specs_;
};

}  // namespace nav
