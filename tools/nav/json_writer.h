// A small JSON writer for machine-readable command output (no third-party library): values are
// written in order, commas and indentation handled here.
//   JsonWriter json;
//   json.BeginObject().Key("count").Number(6982).Key("clock").String("header.stamp").EndObject();
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace nav::cli {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& String(std::string_view value);
  // Non-finite numbers are written as null (JSON has no NaN).
  JsonWriter& Number(double value);
  JsonWriter& Integer(std::int64_t value);
  JsonWriter& Bool(bool value);
  JsonWriter& Null();

  // The document so far, with a final newline once every object and array is closed.
  std::string str() const;

  // "text" with the JSON escapes (quotes, backslash, control characters as \uXXXX).
  static std::string Quote(std::string_view text);

 private:
  void BeforeValue();
  void Close(char bracket);
  void Newline();

  std::string out_;
  struct Level {
    bool is_object = false;
    bool empty = true;
  };
  std::vector<Level> levels_;
  bool after_key_ = false;
};

}  // namespace nav::cli
