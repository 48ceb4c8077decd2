#include "nav/io/text/csv_writer.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "nav/core/error.h"
#include "nav/core/strings.h"

namespace nav {
namespace {

void AppendNumber(std::string* out, double value) {
  if (std::isnan(value)) return;
  char buffer[32];
  // Whole numbers below 2^53 (sequence numbers, stamps' secs and nsecs) as integers, as bagpy and
  // pandas write integer fields ("25000000", not the shorter "2.5e+07"); both read back exactly.
  constexpr double kMaxExactInteger = 9007199254740992.0;
  if (std::fabs(value) < kMaxExactInteger && std::trunc(value) == value) {
    const auto [ptr, ec] =
        std::to_chars(buffer, buffer + sizeof(buffer), static_cast<std::int64_t>(value));
    out->append(buffer, ec == std::errc() ? ptr : buffer);
    if (std::signbit(value) && value == 0.0) out->insert(out->size() - 1, "-");
    return;
  }
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, ec == std::errc() ? ptr : buffer);
}

void AppendText(std::string* out, const std::string& text, bool quote_text = true) {
  const bool quote = quote_text && (text.find_first_of(",\"\r\n") != std::string::npos ||
                                    (!text.empty() && (text.front() == ' ' || text.back() == ' ')));
  if (!quote) {
    out->append(text);
    return;
  }
  out->push_back('"');
  for (const char c : text) {
    if (c == '"') out->push_back('"');
    out->push_back(c);
  }
  out->push_back('"');
}

// rostopic's array element names: "orientation_covariance[3]" -> "orientation_covariance3".
std::string RostopicName(const std::string& name) {
  std::string out;
  out.reserve(name.size() + 6);
  out = "field.";
  for (const char c : name) {
    if (c != '[' && c != ']') out.push_back(c);
  }
  return out;
}

// One output column: a table column, or a stamp pair written as one column of ns.
struct OutColumn {
  std::string name;
  const Column* column = nullptr;
  const Column* nsecs = nullptr;  // set when `column` holds the .secs of a stamp pair
};

std::vector<OutColumn> OutputColumns(const MessageTable& table, CsvStyle style) {
  std::vector<OutColumn> out;
  for (const Column& column : table.columns) {
    if (style == CsvStyle::kRostopic && column.kind == Column::Kind::kNumber) {
      if (EndsWith(column.name, ".nsecs") &&
          table.Find(column.name.substr(0, column.name.size() - 6) + ".secs") != nullptr) {
        continue;  // written with its .secs
      }
      if (EndsWith(column.name, ".secs")) {
        const std::string stem = column.name.substr(0, column.name.size() - 5);
        if (const Column* nsecs = table.Find(stem + ".nsecs")) {
          if (nsecs->kind == Column::Kind::kNumber) {
            out.push_back({RostopicName(stem), &column, nsecs});
            continue;
          }
        }
      }
    }
    out.push_back(
        {style == CsvStyle::kRostopic ? RostopicName(column.name) : column.name, &column, nullptr});
  }
  return out;
}

void AppendValue(std::string* out, const OutColumn& column, std::size_t row, bool quote_text) {
  if (column.nsecs != nullptr) {
    const double secs = column.column->numbers[row];
    const double nsecs = column.nsecs->numbers[row];
    if (std::isnan(secs) || std::isnan(nsecs)) return;
    // ns = secs * 1e9 + nsecs, in integers (exact).
    out->append(std::to_string(static_cast<long long>(secs) * kNanosPerSecond +
                               static_cast<long long>(nsecs)));
    return;
  }
  if (column.column->kind == Column::Kind::kNumber) {
    AppendNumber(out, column.column->numbers[row]);
  } else {
    AppendText(out, column.column->texts[row], quote_text);
  }
}

}  // namespace

std::string FormatSecondsExact(TimeNs t_ns) {
  const bool negative = t_ns < 0;
  const unsigned long long magnitude = negative ? 0ULL - static_cast<unsigned long long>(t_ns)
                                                : static_cast<unsigned long long>(t_ns);
  std::string out = (negative ? "-" : "") + std::to_string(magnitude / kNanosPerSecond);
  unsigned long long fraction = magnitude % kNanosPerSecond;
  if (fraction == 0) return out;
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), ".%09llu", fraction);
  std::string digits = buffer;
  while (digits.back() == '0') digits.pop_back();
  return out + digits;
}

std::string WriteCsv(const MessageTable& table, const CsvWriteOptions& options) {
  const std::size_t rows = table.size();
  for (const Column& column : table.columns) {
    if (column.size() != rows) {
      throw Error("WriteCsv: column '" + column.name + "' of " + table.topic + " has " +
                  std::to_string(column.size()) + " values, expected " + std::to_string(rows));
    }
  }
  const bool with_time = !table.record_time_ns.empty();
  const std::vector<OutColumn> columns = OutputColumns(table, options.style);
  std::string out;
  out.reserve(64 + rows * (16 + 12 * columns.size()));
  if (options.style != CsvStyle::kHeaderless) {
    bool first = true;
    if (with_time) {
      out.append(options.style == CsvStyle::kRostopic ? "%time" : "Time");
      first = false;
    }
    for (const OutColumn& column : columns) {
      if (!first) out.push_back(',');
      AppendText(&out, column.name);
      first = false;
    }
    out.append(options.line_ending);
  }
  for (std::size_t row = 0; row < rows; ++row) {
    bool first = true;
    if (with_time) {
      out.append(options.style == CsvStyle::kRostopic
                     ? std::to_string(table.record_time_ns[row])
                     : FormatSecondsExact(table.record_time_ns[row]));
      first = false;
    }
    for (const OutColumn& column : columns) {
      if (!first) out.push_back(',');
      AppendValue(&out, column, row, options.quote_text);
      first = false;
    }
    out.append(options.line_ending);
  }
  return out;
}

void WriteCsvFile(const std::string& path, const MessageTable& table,
                  const CsvWriteOptions& options) {
  const std::string text = WriteCsv(table, options);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw FileError(path, std::string("cannot open for writing: ") + std::strerror(errno));
  file.write(text.data(), static_cast<std::streamsize>(text.size()));
  file.close();
  if (!file) throw FileError(path, "write failed (disk full?)");
}

}  // namespace nav
