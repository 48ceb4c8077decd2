#include "nav/io/text/csv_names.h"

#include <algorithm>
#include <cstdint>
#include <map>

#include "nav/core/error.h"

namespace nav::csv {

std::string RostopicArrayName(const std::string& name) {
  std::size_t digits = name.size();
  while (digits > 0 && name[digits - 1] >= '0' && name[digits - 1] <= '9') --digits;
  if (digits == name.size() || digits < 10) return name;
  if (name.compare(digits - 10, 10, "covariance") != 0) return name;
  return name.substr(0, digits) + "[" + name.substr(digits) + "]";
}

std::string LastComponent(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

void MakeNamesUnique(std::vector<std::string>* names) {
  std::map<std::string, int> seen;
  for (std::size_t i = 0; i < names->size(); ++i) {
    std::string& name = (*names)[i];
    if (name.empty()) name = "col" + std::to_string(i);
    const int count = ++seen[name];
    if (count > 1) name += "_" + std::to_string(count);
  }
}

std::string FileStem(const std::string& path) {
  std::string stem = path.substr(path.find_last_of("/\\") + 1);
  const std::size_t colon = stem.rfind(':');  // "archive.zip:member.csv"
  if (colon != std::string::npos) stem = stem.substr(colon + 1);
  const std::size_t dot = stem.rfind('.');
  if (dot != std::string::npos && dot > 0) stem.resize(dot);
  return stem;
}

std::vector<std::string> ApplyColumnMap(const ColumnMap& map, const std::string& file,
                                        std::vector<std::string>* names) {
  std::vector<std::string> done;
  std::vector<std::string> original = *names;
  for (const ColumnMapEntry& entry : map.entries) {
    const auto it = std::find(original.begin(), original.end(), entry.column);
    if (it == original.end()) continue;
    const std::size_t index = static_cast<std::size_t>(it - original.begin());
    for (std::size_t j = 0; j < names->size(); ++j) {
      if (j != index && (*names)[j] == entry.field) {
        throw FileErrorAtLine(map.source, static_cast<std::uint64_t>(entry.line),
                              "'" + entry.field + "' already names another column of " + file +
                                  ": map that column too, or choose another name");
      }
    }
    (*names)[index] = entry.field;
    done.push_back(entry.column + " -> " + entry.field);
  }
  return done;
}

}  // namespace nav::csv
