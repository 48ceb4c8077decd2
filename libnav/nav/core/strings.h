// The small string functions every module uses (prefix and suffix tests, ASCII case, trimming,
// comma lists, fixed decimals): one definition here instead of a copy in each reader. All work on
// string_views without allocating, except those that return a new string.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace nav {

// The characters Trim removes unless told otherwise: spaces and tabs (text fields, CSV cells).
inline constexpr std::string_view kSpacesAndTabs = " \t";
// Every C-locale whitespace character (std::isspace): space, \t, \n, \v, \f, \r.
inline constexpr std::string_view kWhitespace = " \t\n\v\f\r";

inline bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() && text.substr(0, prefix.size()) == prefix;
}

inline bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// ASCII case conversion (other bytes unchanged, as std::tolower / std::toupper in the C locale).
inline char ToLowerAscii(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; }
inline char ToUpperAscii(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 32) : c; }
inline std::string ToLower(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = ToLowerAscii(c);
  return lower;
}
inline std::string ToUpper(std::string_view text) {
  std::string upper(text);
  for (char& c : upper) c = ToUpperAscii(c);
  return upper;
}

inline bool IsOneOf(char c, std::string_view characters) {
  for (char k : characters) {
    if (c == k) return true;
  }
  return false;
}

// `text` without the `characters` at its start / end / both ends.
inline std::string_view TrimLeft(std::string_view text,
                                 std::string_view characters = kSpacesAndTabs) {
  while (!text.empty() && IsOneOf(text.front(), characters)) text.remove_prefix(1);
  return text;
}
inline std::string_view TrimRight(std::string_view text,
                                  std::string_view characters = kSpacesAndTabs) {
  while (!text.empty() && IsOneOf(text.back(), characters)) text.remove_suffix(1);
  return text;
}
inline std::string_view Trim(std::string_view text, std::string_view characters = kSpacesAndTabs) {
  return TrimRight(TrimLeft(text, characters), characters);
}

// Appends `item` to a list, after `separator` unless the list is empty ("a, b, c").
inline void AppendToList(std::string& list, std::string_view item,
                         std::string_view separator = ", ") {
  if (!list.empty()) list += separator;
  list += item;
}

// The items joined with `separator` ("a, b, c"; "" for none).
inline std::string Join(const std::vector<std::string>& items, std::string_view separator = ", ") {
  std::string joined;
  for (const std::string& item : items) AppendToList(joined, item, separator);
  return joined;
}

// value with `digits` significant digits ("%.*g"; "nan" for any non-finite value), for tables and
// messages.
inline std::string Significant(double value, int digits = 6) {
  if (!std::isfinite(value)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  return buffer;
}

// value with `digits` decimals ("%.*f"), for messages.
inline std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

}  // namespace nav
