// The definition of every file the commands write (nav closed-form, nav optimise, nav compare,
// nav run): its name, kind, frame and columns with their units. A file name means one schema and
// one frame in every command; docs/formats/outputs.md is the same list for people.
#pragma once

#include <string_view>
#include <vector>

namespace nav::output {

enum class FileKind { kCsv, kTum, kText, kGeoJson, kHtml };

enum class ColumnType {
  kNumber,          // a number in every row, finite
  kOptionalNumber,  // a number, "nan", "inf" or empty (not known / not applicable)
  kText,            // a word or text (quoted when it holds a comma, quote or line break)
  kValue,           // a name/value table's value: a number, or a word for a choice ("eye")
};

struct ColumnSpec {
  std::string_view name;
  std::string_view unit;  // "s", "m", "rad", "T", "m/s", ... "-" for dimensionless or text
  ColumnType type = ColumnType::kOptionalNumber;
};

struct FileSpec {
  std::string_view name;  // the file name, the same in every command and folder
  FileKind kind = FileKind::kCsv;
  std::string_view frame;           // positions' and angles' frame, and the time origin
  std::string_view what;            // one line: what a row is
  std::vector<ColumnSpec> columns;  // CSV: the header row; TUM: the fields of a line
};

// Every defined file, in the order of docs/formats/outputs.md.
const std::vector<FileSpec>& OutputFiles();
// The definition of `name` (a file name without folder), or nullptr.
const FileSpec* FindOutputFile(std::string_view name);
// As FindOutputFile, but throws nav::Error for a name that has no definition.
const FileSpec& OutputFile(std::string_view name);

// The columns of every name/value table: name,value,unit,sigma,ci95_low,ci95_high.
const std::vector<ColumnSpec>& NameValueColumns();

}  // namespace nav::output
