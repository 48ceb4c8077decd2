// Writing MessageTables as CSV, in the styles ReadCsv reads (docs/formats/csv-nmea.md), so that
// tests, benchmarks and the simulator produce files that go through the real reading path.
#pragma once

#include <string>

#include "nav/io/message_table.h"

namespace nav {

enum class CsvStyle {
  // bagpy message_by_topic: `Time` (record time, decimal seconds, exact to the ns) first, then
  // every column under its own name.
  kBagpy,
  // rostopic echo -p: `%time` (ns) first, names prefixed "field.", a stamp held as <name>.secs +
  // <name>.nsecs written as one column of ns, arrays "x[3]" written "x3".
  kRostopic,
  // No header row; the record time (decimal seconds) first when the table has one.
  kHeaderless,
};

struct CsvWriteOptions {
  CsvStyle style = CsvStyle::kBagpy;
  std::string line_ending = "\n";
  // false: text fields are written as they are, never quoted (a raw sentence then spills over
  // several fields, as a hand-made export does; docs/loading.md "Real-log quirks").
  bool quote_text = true;
};

// The CSV text of `table`. Numbers use the shortest representation that reads back to the same
// double (std::to_chars), whole numbers below 2^53 written as integers (-0 as "-0"); NaN is an
// empty field. Text fields are quoted when they hold a comma,
// a quote, CR or LF, or start or end with a space (quotes doubled inside). Throws nav::Error when
// the columns' lengths differ from the table's row count.
std::string WriteCsv(const MessageTable& table, const CsvWriteOptions& options = {});

// Writes WriteCsv(table) to `path`; throws nav::Error naming the file when it cannot be written.
void WriteCsvFile(const std::string& path, const MessageTable& table,
                  const CsvWriteOptions& options = {});

// Decimal seconds of a time in ns, exact and without trailing zeros ("1678937272.7380543").
std::string FormatSecondsExact(TimeNs t_ns);

}  // namespace nav
