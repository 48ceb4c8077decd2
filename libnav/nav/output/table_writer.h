// The one writer of the output files (docs/formats/outputs.md): CSV tables and TUM trajectories.
// Numbers are written in the shortest form that reads back to the same double (std::to_chars),
// straight into a large buffer that goes to the file in big writes; no string is built per value.
// Every finite double, -0.0, the infinities and subnormals read back bit-identically with
// strtod/std::from_chars; NaN is written "nan" (its sign and payload are not kept).
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/drive.h"
#include "nav/core/time.h"
#include "nav/output/output_files.h"

namespace nav::output {

// Appends the shortest round-trip text of `value` ("nan" for any NaN, "inf", "-inf") at `out`,
// which must have room for kMaxNumberChars; returns the end.
inline constexpr std::size_t kMaxNumberChars = 32;
char* FormatNumber(char* out, double value);

// FormatNumber's text as a string (the text a CSV field of `value` holds).
std::string NumberText(double value);

// Appends the exact decimal seconds of `t_ns` ("1678937272.738054301", trailing zeros dropped).
char* FormatSecondsExact(char* out, TimeNs t_ns);

// A file written through one buffer. Throws nav::Error naming the file when it cannot be opened or
// written (also from Close, which a caller must call to see a late write error).
class BufferedFile {
 public:
  explicit BufferedFile(const std::string& path, std::size_t buffer_bytes = 1 << 20);
  ~BufferedFile();  // closes without throwing; call Close() to see errors
  BufferedFile(const BufferedFile&) = delete;
  BufferedFile& operator=(const BufferedFile&) = delete;

  void Append(std::string_view text);
  void Append(char c);
  void AppendNumber(double value);
  void AppendSecondsExact(TimeNs t_ns);
  void Close();
  const std::string& path() const { return path_; }

  // Room for at most `bytes` more characters in the buffer (flushing first when needed): write
  // them at the returned pointer, then Commit the end of what was written. For writers that fill
  // a whole row at once.
  char* Reserve(std::size_t bytes);
  void Commit(const char* end) { used_ = static_cast<std::size_t>(end - buffer_.data()); }

 private:
  void Flush();

  std::string path_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
};

// A CSV file of one definition (output_files.h): its header row first, then rows of exactly
// as many fields as the definition has columns (a row of another length is a programming error
// and throws nav::Error). Fields that hold a comma, quote, CR or LF are quoted.
class CsvWriter {
 public:
  // Writes `dir`/spec.name (the folder must exist).
  CsvWriter(const std::string& dir, const FileSpec& spec);
  // Looks the definition up by file name (throws nav::Error for an undefined name).
  CsvWriter(const std::string& dir, std::string_view file_name);

  CsvWriter& Number(double value);
  CsvWriter& Integer(long long value);
  CsvWriter& Text(std::string_view text);
  CsvWriter& Empty();  // an empty field (an optional value that is absent)
  void EndRow();
  // Writes `rows` whole rows of parallel series (WriteSeriesCsv), past the end of a shorter
  // column NaN; `columns` must match the definition's columns in number.
  void WriteSeriesRows(const std::vector<const std::vector<double>*>& columns, std::size_t rows);
  void Close();  // throws when a row is unfinished or the file could not be written
  const std::string& path() const { return file_.path(); }

 private:
  void Separator();

  const FileSpec& spec_;
  BufferedFile file_;
  std::size_t field_ = 0;
};

// A table of the name/value kind (constants, calibrations, globals): name,value,unit,sigma,
// ci95_low,ci95_high. NaN sigma or bounds are written empty ("not known").
class NameValueWriter {
 public:
  NameValueWriter(const std::string& dir, std::string_view file_name);
  void Add(std::string_view name, double value, std::string_view unit, double sigma = kNaN,
           double ci95_low = kNaN, double ci95_high = kNaN);
  // With the normal 95 % interval value -+ 1.96 sigma (all empty when sigma is NaN).
  void AddWithSigma(std::string_view name, double value, std::string_view unit, double sigma) {
    Add(name, value, unit, sigma, value - 1.96 * sigma, value + 1.96 * sigma);
  }
  // A value that is a word ("eye", "drive") or an exact decimal, no uncertainty.
  void AddText(std::string_view name, std::string_view value, std::string_view unit = "-");
  void Close() { csv_.Close(); }

 private:
  CsvWriter csv_;
};

// A TUM trajectory file ("t x y z qx qy qz qw", t absolute seconds = t0 + t_s, z = 0, the
// quaternion a rotation by yaw about z: qz = sin(yaw/2), qw = cos(yaw/2)), after the header comment
// of its definition. Rows with a non-finite position are left out; a non-finite yaw is written as
// 0.
void WriteTum(const std::string& dir, std::string_view file_name, TimeNs t0_ns,
              const std::vector<double>& t_s, const std::vector<double>& east_m,
              const std::vector<double>& north_m, const std::vector<double>& yaw_rad);

// A CSV of parallel series under `file_name`'s definition: one row per index of the longest,
// the shorter ones padded with NaN. The definition's columns and `columns` match in number.
// A value equal (bit for bit) to the one above it in its column reuses that text.
void WriteSeriesCsv(const std::string& dir, std::string_view file_name,
                    const std::vector<const std::vector<double>*>& columns);

// Creates `dir` (and its parents) or throws nav::Error naming it.
void MakeFolder(const std::string& dir);

}  // namespace nav::output
