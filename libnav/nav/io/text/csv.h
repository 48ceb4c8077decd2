// CSV logs: the bagpy `message_by_topic` and `rostopic echo -p` exports students make, headerless
// CSVs and plain CSVs with short names, read into one MessageTable per file
// (docs/formats/csv-nmea.md describes every variant and the detection rules).
//
//   bagpy       Time,header.seq,header.stamp.secs,...,imu.orientation_covariance,...,VNYMR
//               `Time` (bag record time, decimal seconds) becomes record_time_ns exactly;
//               raw sentences (with CR/LF in quotes) stay text; covariance tuples "(0.0, ...)"
//               become one numeric column per element, name[0]..name[8], as the bag reader
//               names fixed arrays.
//   rostopic    %time,field.header.seq,field.header.stamp,...,field.orientation_covariance0
//               `%time` (ns) becomes record_time_ns; "field." is stripped; a ROS stamp written
//               as one column of nanoseconds becomes <name>.secs and <name>.nsecs (exact);
//               "orientation_covariance0" becomes "orientation_covariance[0]".
//   headerless  the first row is data (numbers, sentences, tuples): columns col0..colN; a raw
//               sentence that spills unquoted over several fields is re-joined into one text
//               column "sentence" (unquoted "(..., ...)" tuples are re-joined likewise).
//   plain       any other header (t, ax, gx, lat, ...): names kept as written.
// A column is a tuple column when 90% of its non-empty values in the first 256 rows are numeric
// tuples of one size N ("(a, b, c)", numpy's "[a b c]"): N numeric columns name[i], a value that
// does not fit gives NaN elements (reported, the row is kept). Otherwise a column is numeric when
// most of its non-empty sampled values parse as numbers (empty values are NaN), else text. Rows
// that do not fit (wrong field count, text in a numeric column, nan/inf, bad time) are skipped and
// counted by kind; file-level problems throw.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "nav/io/file_bytes.h"
#include "nav/io/message_table.h"

namespace nav {

// An explicit column mapping: lines "field = column" rename the CSV column `column` to `field`
// (a name the loader recognises, e.g. accel.x, gyro.z, mag.y, latitude, time). '#' starts a
// comment; blank lines are ignored; names may be quoted with "..." to keep spaces.
struct ColumnMapEntry {
  std::string field;   // the new (canonical) name
  std::string column;  // the name in the CSV (after "field." stripping), or colN when headerless
  int line = 0;        // line in the map file, for errors
};

struct ColumnMap {
  std::string source;  // the map file, for messages
  std::vector<ColumnMapEntry> entries;
  bool empty() const { return entries.empty(); }
};

// Parses map text; throws FileErrorAtLine(name, line, ...) on a malformed line or a column or
// field named twice.
ColumnMap ParseColumnMap(std::string_view text, const std::string& name);
ColumnMap ReadColumnMapFile(const std::string& path);

// A column as ReadCsv sees it before reading the rows: its name (after the column map) and what
// the sampled first rows hold.
struct CsvColumnSketch {
  std::string_view name;
  bool text = false;           // a text column
  bool sentence_like = false;  // a sampled value holds '$' or "GGA," (a raw sentence)
};

// Which columns to store, one flag per sketched column. The others are read past: their values are
// not stored, but numeric and tuple ones are checked as stored ones are (the same rows are kept,
// the same warnings given); MessageTable::unread_columns names them.
using CsvColumnSelection = std::function<std::vector<bool>(const std::vector<CsvColumnSketch>&)>;

struct CsvReadOptions {
  ColumnMap column_map;
  CsvColumnSelection select_columns;  // empty: every column is stored
  // Threads for files over 2 MiB: 2 splits the rows in two halves at a row boundary (the result
  // is identical to a single-threaded read). Two halve the wall time on an idle machine but cost
  // more CPU and lose when the cores are busy (docs/benchmarks.md, "CSV loading"), hence the
  // default of 1.
  int threads = 1;
};

// Reads CSV bytes into LogContents with one table (format "bagpy-csv", "rostopic-csv" or "csv").
// Throws nav::Error for an empty file, binary data, a file without data rows, or no valid row.
LogContents ReadCsv(const ByteView& bytes, const CsvReadOptions& options = {});
LogContents ReadCsvFile(const std::string& path, const CsvReadOptions& options = {});

// True when the bytes look like CSV text: no binary bytes in the first 4 KiB and a first line
// with at least one comma. (For format sniffing; ReadCsv does its own, stricter checks.)
bool LooksLikeCsv(std::string_view bytes);

}  // namespace nav
