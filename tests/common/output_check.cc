#include "common/output_check.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nav/output/output_files.h"

namespace nav::testing {

namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back().push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back().push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back().push_back(c);
    }
  }
  return fields;
}

// The whole field as a double (std::from_chars: "nan", "inf" included), or false.
bool ParseNumber(const std::string& field, double* value) {
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  return ec == std::errc() && ptr == end && !field.empty();
}

std::string Where(const std::string& path, std::size_t line) {
  return path + ":" + std::to_string(line) + ": ";
}

void CheckField(const std::string& path, std::size_t line, const output::ColumnSpec& column,
                const std::string& field, std::vector<std::string>* problems) {
  double value = 0.0;
  const std::string where = Where(path, line) + std::string(column.name) + " ";
  switch (column.type) {
    case output::ColumnType::kNumber:
      if (!ParseNumber(field, &value) || !std::isfinite(value)) {
        problems->push_back(where + "must be a finite number, is '" + field + "'");
      }
      break;
    case output::ColumnType::kOptionalNumber:
      if (!field.empty() && !ParseNumber(field, &value)) {
        problems->push_back(where + "must be a number or empty, is '" + field + "'");
      }
      break;
    case output::ColumnType::kValue:
      if (field.empty()) problems->push_back(where + "is empty");
      break;
    case output::ColumnType::kText:
      break;
  }
}

void CheckCsv(const std::string& path, const output::FileSpec& spec,
              std::vector<std::string>* problems) {
  const std::vector<std::vector<std::string>> rows = ReadCsvRows(path);
  std::vector<std::string> header;
  for (const output::ColumnSpec& c : spec.columns) header.emplace_back(c.name);
  if (rows.empty() || rows[0] != header) {
    problems->push_back(path + ": header is not the definition's columns");
    return;
  }
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].size() != header.size()) {
      problems->push_back(Where(path, r + 1) + std::to_string(rows[r].size()) + " fields, " +
                          std::to_string(header.size()) + " expected");
      continue;
    }
    for (std::size_t c = 0; c < header.size(); ++c) {
      CheckField(path, r + 1, spec.columns[c], rows[r][c], problems);
    }
  }
}

void CheckTum(const std::string& path, std::vector<std::string>* problems) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line) || line.rfind("# t x y z qx qy qz qw", 0) != 0) {
    problems->push_back(path + ": no TUM header comment");
  }
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::vector<double> values;
    std::string field;
    double value = 0.0;
    while (fields >> field) {
      if (!ParseNumber(field, &value) || !std::isfinite(value)) break;
      values.push_back(value);
    }
    if (values.size() != 8 || !fields.eof()) {
      problems->push_back(Where(path, number) + "not 8 finite numbers: " + line);
      continue;
    }
    const double norm =
        std::hypot(std::hypot(values[4], values[5]), std::hypot(values[6], values[7]));
    if (values[3] != 0.0 || std::abs(norm - 1.0) > 1e-12) {
      problems->push_back(Where(path, number) + "z not 0 or quaternion not unit: " + line);
    }
  }
}

}  // namespace

std::vector<std::vector<std::string>> ReadCsvRows(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) rows.push_back(SplitCsvLine(line));
  return rows;
}

std::map<std::string, std::vector<std::string>> ReadNameValues(const std::string& path) {
  std::map<std::string, std::vector<std::string>> values;
  const std::vector<std::vector<std::string>> rows = ReadCsvRows(path);
  for (std::size_t r = 1; r < rows.size(); ++r) values[rows[r][0]] = rows[r];
  return values;
}

std::vector<std::string> CheckOutputFile(const std::string& path) {
  std::vector<std::string> problems;
  const std::string name = std::filesystem::path(path).filename().string();
  const output::FileSpec* spec = output::FindOutputFile(name);
  if (spec == nullptr) return {path + ": no definition for " + name};
  if (!std::filesystem::exists(path)) return {path + ": missing"};
  switch (spec->kind) {
    case output::FileKind::kCsv:
      CheckCsv(path, *spec, &problems);
      break;
    case output::FileKind::kTum:
      CheckTum(path, &problems);
      break;
    case output::FileKind::kGeoJson: {
      std::ifstream in(path);
      if (in.get() != '{') problems.push_back(path + ": not a JSON object");
      break;
    }
    case output::FileKind::kText:
    case output::FileKind::kHtml:
      break;
  }
  return problems;
}

}  // namespace nav::testing
