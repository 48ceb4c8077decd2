#include "nav/output/table_writer.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "nav/core/error.h"

namespace nav::output {

char* FormatNumber(char* out, double value) {
  if (std::isnan(value)) {
    std::memcpy(out, "nan", 3);
    return out + 3;
  }
  // Shortest round trip (GCC 12's Ryu-based overload); "inf" / "-inf" for the infinities.
  return std::to_chars(out, out + kMaxNumberChars, value).ptr;
}

std::string NumberText(double value) {
  char buffer[kMaxNumberChars];
  return std::string(buffer, FormatNumber(buffer, value));
}

char* FormatSecondsExact(char* out, TimeNs t_ns) {
  if (t_ns < 0) *out++ = '-';
  const unsigned long long magnitude = t_ns < 0 ? 0ULL - static_cast<unsigned long long>(t_ns)
                                                : static_cast<unsigned long long>(t_ns);
  out = std::to_chars(out, out + 24, magnitude / kNanosPerSecond).ptr;
  unsigned long long fraction = magnitude % kNanosPerSecond;
  if (fraction == 0) return out;
  *out++ = '.';
  int digits = 9;
  while (fraction % 10 == 0) fraction /= 10, --digits;
  for (int i = digits - 1; i >= 0; --i, fraction /= 10)
    out[i] = static_cast<char>('0' + fraction % 10);
  return out + digits;
}

// ---- BufferedFile ------------------------------------------------------------------------------

BufferedFile::BufferedFile(const std::string& path, std::size_t buffer_bytes)
    : path_(path), file_(std::fopen(path.c_str(), "wb"), &std::fclose), buffer_(buffer_bytes) {
  if (!file_)
    throw FileError(path, std::string("cannot open for writing: ") + std::strerror(errno));
}

BufferedFile::~BufferedFile() {
  if (file_ && used_ > 0) std::fwrite(buffer_.data(), 1, used_, file_.get());
}

void BufferedFile::Flush() {
  if (used_ > 0 && std::fwrite(buffer_.data(), 1, used_, file_.get()) != used_) {
    throw FileError(path_, std::string("write failed: ") + std::strerror(errno));
  }
  used_ = 0;
}

char* BufferedFile::Reserve(std::size_t bytes) {
  if (used_ + bytes > buffer_.size()) {
    Flush();
    if (bytes > buffer_.size()) buffer_.resize(bytes);
  }
  return buffer_.data() + used_;
}

void BufferedFile::Append(std::string_view text) {
  std::memcpy(Reserve(text.size()), text.data(), text.size());
  used_ += text.size();
}

void BufferedFile::Append(char c) {
  *Reserve(1) = c;
  ++used_;
}

void BufferedFile::AppendNumber(double value) {
  char* begin = Reserve(kMaxNumberChars);
  used_ += static_cast<std::size_t>(FormatNumber(begin, value) - begin);
}

void BufferedFile::AppendSecondsExact(TimeNs t_ns) {
  char* begin = Reserve(kMaxNumberChars);
  used_ += static_cast<std::size_t>(FormatSecondsExact(begin, t_ns) - begin);
}

void BufferedFile::Close() {
  if (!file_) return;
  Flush();
  std::FILE* file = file_.release();
  const bool failed = std::ferror(file) != 0;
  if (std::fclose(file) != 0 || failed) throw FileError(path_, "write failed (disk full?)");
}

// ---- CsvWriter ---------------------------------------------------------------------------------

namespace {

std::string PathIn(const std::string& dir, std::string_view name) {
  return (std::filesystem::path(dir) / std::string(name)).string();
}

bool NeedsQuotes(std::string_view text) {
  return text.find_first_of(",\"\r\n") != std::string_view::npos;
}

void AppendField(BufferedFile& file, std::string_view text) {
  if (!NeedsQuotes(text)) {
    file.Append(text);
    return;
  }
  file.Append('"');
  for (const char c : text) {
    if (c == '"') file.Append('"');
    file.Append(c);
  }
  file.Append('"');
}

}  // namespace

CsvWriter::CsvWriter(const std::string& dir, const FileSpec& spec)
    : spec_(spec), file_(PathIn(dir, spec.name)) {
  if (spec.kind != FileKind::kCsv) {
    throw Error("CsvWriter: " + std::string(spec.name) + " is not defined as a CSV file");
  }
  for (std::size_t c = 0; c < spec.columns.size(); ++c) {
    if (c > 0) file_.Append(',');
    file_.Append(spec.columns[c].name);
  }
  file_.Append('\n');
}

CsvWriter::CsvWriter(const std::string& dir, std::string_view file_name)
    : CsvWriter(dir, OutputFile(file_name)) {}

void CsvWriter::Separator() {
  if (field_ >= spec_.columns.size()) {
    throw Error(file_.path() + ": a row of more than the " + std::to_string(spec_.columns.size()) +
                " columns of " + std::string(spec_.name));
  }
  if (field_++ > 0) file_.Append(',');
}

CsvWriter& CsvWriter::Number(double value) {
  Separator();
  file_.AppendNumber(value);
  return *this;
}

CsvWriter& CsvWriter::Integer(long long value) {
  Separator();
  char buffer[24];
  file_.Append(
      std::string_view(buffer, std::to_chars(buffer, buffer + sizeof(buffer), value).ptr - buffer));
  return *this;
}

CsvWriter& CsvWriter::Text(std::string_view text) {
  Separator();
  AppendField(file_, text);
  return *this;
}

CsvWriter& CsvWriter::Empty() {
  Separator();
  return *this;
}

void CsvWriter::EndRow() {
  if (field_ != spec_.columns.size()) {
    throw Error(file_.path() + ": a row of " + std::to_string(field_) + " fields, " +
                std::string(spec_.name) + " has " + std::to_string(spec_.columns.size()));
  }
  file_.Append('\n');
  field_ = 0;
}

void CsvWriter::Close() {
  if (field_ != 0) throw Error(file_.path() + ": closed inside a row");
  file_.Close();
}

// ---- Name/value tables, series, TUM ------------------------------------------------------------

NameValueWriter::NameValueWriter(const std::string& dir, std::string_view file_name)
    : csv_(dir, file_name) {
  if (OutputFile(file_name).columns.size() != NameValueColumns().size()) {
    throw Error(std::string(file_name) + " is not defined as a name/value table");
  }
}

void NameValueWriter::Add(std::string_view name, double value, std::string_view unit, double sigma,
                          double ci95_low, double ci95_high) {
  csv_.Text(name).Number(value).Text(unit);
  for (const double v : {sigma, ci95_low, ci95_high}) {
    if (std::isnan(v)) {
      csv_.Empty();
    } else {
      csv_.Number(v);
    }
  }
  csv_.EndRow();
}

void NameValueWriter::AddText(std::string_view name, std::string_view value,
                              std::string_view unit) {
  csv_.Text(name).Text(value).Text(unit).Empty().Empty().Empty().EndRow();
}

void WriteSeriesCsv(const std::string& dir, std::string_view file_name,
                    const std::vector<const std::vector<double>*>& columns) {
  const FileSpec& spec = OutputFile(file_name);
  if (spec.columns.size() != columns.size()) {
    throw Error("WriteSeriesCsv: " + std::string(file_name) + " has " +
                std::to_string(spec.columns.size()) + " columns, given " +
                std::to_string(columns.size()));
  }
  std::size_t rows = 0;
  for (const std::vector<double>* column : columns) rows = std::max(rows, column->size());
  CsvWriter csv(dir, spec);  // the header row
  csv.WriteSeriesRows(columns, rows);
  csv.Close();
}

void CsvWriter::WriteSeriesRows(const std::vector<const std::vector<double>*>& columns,
                                std::size_t rows) {
  if (field_ != 0 || columns.size() != spec_.columns.size()) {
    throw Error(file_.path() + ": series rows of " + std::to_string(columns.size()) +
                " columns inside a row or for the " + std::to_string(spec_.columns.size()) +
                " of " + std::string(spec_.name));
  }
  // The last text of each column: a repeated value (flags, held values, NaN padding) is copied.
  struct Last {
    std::uint64_t bits = 0;
    bool valid = false;
    std::uint8_t size = 0;
    char text[kMaxNumberChars] = {};
  };
  std::vector<Last> last(columns.size());
  // Every field fits kMaxNumberChars; a copied text is moved as a whole kMaxNumberChars block.
  const std::size_t row_bytes = columns.size() * (kMaxNumberChars + 1) + kMaxNumberChars;
  for (std::size_t r = 0; r < rows; ++r) {
    char* const begin = file_.Reserve(row_bytes);
    char* out = begin;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c > 0) *out++ = ',';
      const std::vector<double>& column = *columns[c];
      const double value = r < column.size() ? column[r] : kNaN;
      std::uint64_t bits = 0;
      std::memcpy(&bits, &value, sizeof(bits));
      Last& previous = last[c];
      if (previous.valid && previous.bits == bits) {
        std::memcpy(out, previous.text, kMaxNumberChars);
        out += previous.size;
        continue;
      }
      char* const end = FormatNumber(out, value);
      previous.bits = bits;
      previous.valid = true;
      previous.size = static_cast<std::uint8_t>(end - out);
      std::memcpy(previous.text, out, previous.size);
      out = end;
    }
    *out++ = '\n';
    file_.Commit(out);
  }
}

void WriteTum(const std::string& dir, std::string_view file_name, TimeNs t0_ns,
              const std::vector<double>& t_s, const std::vector<double>& east_m,
              const std::vector<double>& north_m, const std::vector<double>& yaw_rad) {
  const FileSpec& spec = OutputFile(file_name);
  if (spec.kind != FileKind::kTum) throw Error(std::string(file_name) + " is not a TUM file");
  BufferedFile file(PathIn(dir, file_name));
  file.Append("# t x y z qx qy qz qw (TUM; ");
  file.Append(spec.frame);
  file.Append(")\n");
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    if (!std::isfinite(east_m[k]) || !std::isfinite(north_m[k])) continue;
    const double yaw = std::isfinite(yaw_rad[k]) ? yaw_rad[k] : 0.0;
    file.AppendSecondsExact(t0_ns + SecondsToNanos(t_s[k]));  // absolute, ns digits exact
    file.Append(' ');
    file.AppendNumber(east_m[k]);
    file.Append(' ');
    file.AppendNumber(north_m[k]);
    file.Append(" 0 0 0 ");
    file.AppendNumber(std::sin(0.5 * yaw));
    file.Append(' ');
    file.AppendNumber(std::cos(0.5 * yaw));
    file.Append('\n');
  }
  file.Close();
}

void MakeFolder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw FileError(dir, "cannot create output folder: " + ec.message());
}

}  // namespace nav::output
