// The column map of CSV reading (csv.h): "field = column" lines.
#include <algorithm>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/text/csv.h"

namespace nav {

ColumnMap ParseColumnMap(std::string_view text, const std::string& name) {
  ColumnMap map;
  map.source = name;
  int line_number = 0;
  std::size_t pos = 0;
  const auto unquote = [](std::string_view v) {
    v = Trim(v);
    if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
    return std::string(v);
  };
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    if (Trim(line).empty()) continue;
    const std::size_t equals = line.find('=');
    if (equals == std::string_view::npos) {
      throw FileErrorAtLine(name, line_number,
                            "expected 'field = column', got '" + std::string(line) + "'");
    }
    ColumnMapEntry entry;
    entry.field = unquote(line.substr(0, equals));
    entry.column = unquote(line.substr(equals + 1));
    entry.line = line_number;
    if (entry.field.empty() || entry.column.empty()) {
      throw FileErrorAtLine(name, line_number, "expected 'field = column' with both names");
    }
    for (const ColumnMapEntry& other : map.entries) {
      if (other.field == entry.field || other.column == entry.column) {
        throw FileErrorAtLine(name, line_number,
                              "'" + (other.field == entry.field ? entry.field : entry.column) +
                                  "' is already mapped on line " + std::to_string(other.line));
      }
    }
    map.entries.push_back(entry);
  }
  return map;
}

ColumnMap ReadColumnMapFile(const std::string& path) {
  const FileBytes bytes(path);
  return ParseColumnMap(bytes.bytes(), path);
}

}  // namespace nav
