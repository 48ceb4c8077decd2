#include "nav/io/text/csv.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <thread>
#include <utility>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/text/csv_names.h"
#include "nav/io/text/csv_records.h"
#include "nav/io/text/text_fields.h"

namespace nav {
namespace {

using csv::ApplyColumnMap;
using csv::Field;
using csv::FileStem;
using csv::IsBlankRecord;
using csv::IsSentence;
using csv::JoinSpills;
using csv::kMaxTupleSize;
using csv::LastComponent;
using csv::MakeNamesUnique;
using csv::NulFinder;
using csv::OpensTuple;
using csv::ParseTuple;
using csv::RecordProblem;
using csv::RecordScanner;
using csv::RostopicArrayName;
using csv::Unescape;

// ---------------------------------------------------------------------------------------------
// The plan: what each logical column becomes.

enum class Role {
  kNumber,         // numeric column (NaN when empty)
  kText,           // text column
  kRecordSeconds,  // bagpy `Time`: decimal seconds -> record_time_ns
  kRecordNanos,    // rostopic `%time`: integer ns -> record_time_ns
  kStampNanos,     // rostopic stamp in one column of ns -> <name>.secs and <name>.nsecs
  kTuple,          // numeric tuples of one size N -> <name>[0] .. <name>[N-1]
};

struct ColumnPlan {
  std::string name;
  Role role = Role::kNumber;
  std::size_t slot = 0;  // index among numeric (kStampNanos: 2 slots, kTuple: N) or text columns
  int tuple_size = 0;    // kTuple: N
  bool stored = true;    // false: read past (checked, not stored; CsvReadOptions::select_columns)
};

// Stored columns take the first slots, read-past ones the slots after them: a row is parsed into
// all slots, and only the first numeric_slots / text_slots are appended to the columns.
struct Plan {
  std::vector<ColumnPlan> columns;
  std::size_t numeric_slots = 0, numeric_slots_read_past = 0;
  std::size_t text_slots = 0, text_slots_read_past = 0;
  bool has_record_time = false;
};

constexpr const char* kSkipFieldCount = "wrong field count";
constexpr const char* kSkipNonNumeric = "non-numeric field";
constexpr const char* kSkipNonFinite = "non-finite field";
constexpr const char* kSkipBadTime = "bad time";
constexpr const char* kSkipUnterminated = "unterminated quote";
constexpr const char* kSkipMalformedQuote = "malformed quoting";
// NUL bytes inside a row: a zeroed block of a damaged file (its rows, line ends included, merged).
constexpr const char* kSkipNulBytes = "NUL bytes (damaged data)";
constexpr std::size_t kMaxLinesPerKind = 5;

// What one range of rows produced.
struct Chunk {
  std::vector<std::vector<double>> numbers;
  std::vector<std::vector<std::string>> texts;
  std::vector<TimeNs> record_times;
  SkipCounts skipped;
  std::map<std::string, std::vector<std::uint64_t>> skip_lines;  // relative to the chunk's start
  std::uint64_t newlines = 0;
  std::size_t end_pos = 0;
  std::size_t rows = 0;
  std::size_t rejoined_rows = 0;
  std::size_t tuple_mismatches = 0;  // kept rows with a tuple that was not N numbers (NaN)
  std::vector<std::uint64_t> tuple_mismatch_lines;
};

class ChunkParser {
 public:
  ChunkParser(const Plan& plan, Chunk* chunk) : plan_(plan), chunk_(chunk) {
    row_numbers_.resize(plan.numeric_slots + plan.numeric_slots_read_past);
    row_texts_.resize(plan.text_slots + plan.text_slots_read_past);
    last_tuple_text_.resize(plan.columns.size());
    last_tuple_values_.resize(row_numbers_.size());
  }

  // Parses rows starting at data[begin] while a row starts before `stop`.
  void Parse(std::string_view data, std::size_t begin, std::size_t stop, std::size_t reserve_rows) {
    chunk_->numbers.assign(plan_.numeric_slots, {});
    chunk_->texts.assign(plan_.text_slots, {});
    for (auto& v : chunk_->numbers) v.reserve(reserve_rows);
    for (auto& v : chunk_->texts) v.reserve(reserve_rows);
    if (plan_.has_record_time) chunk_->record_times.reserve(reserve_rows);
    RecordScanner scanner(data, begin);
    std::vector<Field> raw;
    std::vector<Field> logical;
    RecordProblem problem = RecordProblem::kNone;
    NulFinder nul_bytes(data);
    while (scanner.pos() < stop) {
      const std::uint64_t line = scanner.newlines();
      const std::size_t record_begin = scanner.pos();
      if (!scanner.Next(&raw, &problem)) break;
      if (nul_bytes.Any(record_begin, scanner.pos())) {
        Skip(kSkipNulBytes, line);
        continue;
      }
      if (IsBlankRecord(raw)) continue;
      if (problem != RecordProblem::kNone) {
        Skip(problem == RecordProblem::kUnterminatedQuote ? kSkipUnterminated : kSkipMalformedQuote,
             line);
        continue;
      }
      int joined = 0;
      const std::vector<Field>* fields = &raw;
      if (csv::MaySpill(raw)) {
        joined = JoinSpills(raw, &logical);
        fields = &logical;
      }
      if (fields->size() != plan_.columns.size()) {
        Skip(kSkipFieldCount, line);
        continue;
      }
      if (const char* kind = ParseRow(*fields)) {
        Skip(kind, line);
        continue;
      }
      Commit(line);
      if (joined > 0) ++chunk_->rejoined_rows;
    }
    chunk_->newlines = scanner.newlines();
    chunk_->end_pos = scanner.pos();
  }

 private:
  void Skip(const char* kind, std::uint64_t line) {
    chunk_->skipped.Add(kind);
    std::vector<std::uint64_t>& lines = chunk_->skip_lines[kind];
    if (lines.size() < kMaxLinesPerKind) lines.push_back(line);
  }

  // Parses a row into the row buffers; returns the skip kind, or nullptr when the row is good.
  const char* ParseRow(const std::vector<Field>& fields) {
    row_tuple_mismatch_ = false;
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const ColumnPlan& column = plan_.columns[c];
      const Field& field = fields[c];
      switch (column.role) {
        case Role::kNumber: {
          double value = kNaN;
          const NumberStatus status = ParseDoubleField(field.view(), &value);
          if (status == NumberStatus::kNonNumeric) return kSkipNonNumeric;
          if (status == NumberStatus::kNonFinite) return kSkipNonFinite;
          row_numbers_[column.slot] = status == NumberStatus::kEmpty ? kNaN : value;
          break;
        }
        case Role::kText:
          row_texts_[column.slot] = field;
          break;
        case Role::kRecordSeconds: {
          // Decimal seconds; an integer of 16 or more digits is nanoseconds (1.6e18 s would
          // overflow anyway).
          std::int64_t ns = 0;
          if (field.size >= 16 && ParseInt64Field(field.view(), &ns) &&
              (ns >= 1'000'000'000'000'000LL || ns <= -1'000'000'000'000'000LL)) {
            row_time_ = ns;
            break;
          }
          const std::optional<TimeNs> t = ParseSecondsToNanos(field.view());
          if (!t) return kSkipBadTime;
          row_time_ = *t;
          break;
        }
        case Role::kRecordNanos: {
          std::int64_t t = 0;
          if (!ParseInt64Field(field.view(), &t)) return kSkipBadTime;
          row_time_ = t;
          break;
        }
        case Role::kStampNanos: {
          // One column of ns: secs = floor(ns / 1e9), nsecs = ns - 1e9 secs (both exact).
          std::int64_t ns = 0;
          if (Trim(field.view()).empty()) {
            row_numbers_[column.slot] = row_numbers_[column.slot + 1] = kNaN;
            break;
          }
          if (!ParseInt64Field(field.view(), &ns)) {
            // Not integer ns: decimal seconds, as some exporters write stamps.
            const std::optional<TimeNs> seconds = ParseSecondsToNanos(field.view());
            if (!seconds) return kSkipNonNumeric;
            ns = *seconds;
          }
          std::int64_t secs = ns / kNanosPerSecond;
          std::int64_t nsecs = ns % kNanosPerSecond;
          if (nsecs < 0) {
            nsecs += kNanosPerSecond;
            --secs;
          }
          row_numbers_[column.slot] = static_cast<double>(secs);
          row_numbers_[column.slot + 1] = static_cast<double>(nsecs);
          break;
        }
        case Role::kTuple: {
          // A tuple that is not N numbers does not break the row: its elements become NaN and
          // the mismatch is reported.
          double* out = row_numbers_.data() + column.slot;
          double* last = last_tuple_values_.data() + column.slot;
          std::string_view& last_text = last_tuple_text_[c];
          if (!last_text.empty() && field.view() == last_text) {
            // Covariance tuples repeat row after row: reuse the previous row's parse.
            std::copy(last, last + column.tuple_size, out);
            break;
          }
          const bool empty = Trim(field.view()).empty();
          if (!empty && ParseTuple(field.view(), out, column.tuple_size) == column.tuple_size) {
            last_text = field.view();
            std::copy(out, out + column.tuple_size, last);
          } else {
            last_text = std::string_view();
            std::fill(out, out + column.tuple_size, kNaN);
            if (!empty) row_tuple_mismatch_ = true;
          }
          break;
        }
      }
    }
    return nullptr;
  }

  void Commit(std::uint64_t line) {
    if (row_tuple_mismatch_) {
      ++chunk_->tuple_mismatches;
      if (chunk_->tuple_mismatch_lines.size() < kMaxLinesPerKind) {
        chunk_->tuple_mismatch_lines.push_back(line);
      }
    }
    for (std::size_t i = 0; i < plan_.numeric_slots; ++i) {
      chunk_->numbers[i].push_back(row_numbers_[i]);
    }
    for (std::size_t i = 0; i < plan_.text_slots; ++i) {
      chunk_->texts[i].push_back(Unescape(row_texts_[i]));
    }
    if (plan_.has_record_time) chunk_->record_times.push_back(row_time_);
    ++chunk_->rows;
  }

  const Plan& plan_;
  Chunk* chunk_;
  std::vector<double> row_numbers_;
  std::vector<Field> row_texts_;
  std::vector<std::string_view> last_tuple_text_;  // per column: the last tuple parsed
  std::vector<double> last_tuple_values_;          // its elements, at the column's slots
  TimeNs row_time_ = 0;
  bool row_tuple_mismatch_ = false;  // a tuple of this row was set to NaN
};

// ---------------------------------------------------------------------------------------------
// File-level checks, header detection, naming.

// Offset of the first byte that cannot be in a text file (NUL or a control character other than
// tab, CR, LF, form feed), within the first `limit` bytes; npos when none.
std::size_t FirstBinaryByte(std::string_view bytes, std::size_t limit) {
  const std::size_t n = std::min(bytes.size(), limit);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && c != '\t' && c != '\r' && c != '\n' && c != '\f') return i;
    if (c == 0x7f) return i;
  }
  return std::string_view::npos;
}

// A first record is a header when none of its fields is a number, a sentence or a tuple.
bool IsHeader(const std::vector<Field>& fields) {
  for (const Field& field : fields) {
    double value = 0.0;
    const std::string_view v = field.view();
    const NumberStatus status = ParseDoubleField(v, &value);
    if (status == NumberStatus::kOk || status == NumberStatus::kNonFinite) return false;
    if (IsSentence(v) || OpensTuple(Trim(v))) return false;
  }
  return true;
}

std::string JoinLines(const std::vector<std::uint64_t>& lines, std::uint64_t total) {
  std::string out = lines.size() == 1 ? "line " : "lines ";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(lines[i]);
  }
  if (total > lines.size()) out += ", ...";
  return out;
}

// Counts, over the sample, the values of each column that parse as numbers and that do not.
struct ColumnVotes {
  std::size_t numbers = 0;
  std::size_t texts = 0;
  std::size_t sentences = 0;
  std::size_t sentence_like = 0;  // texts holding '$' or "GGA," anywhere
  std::size_t tuples = 0;         // numeric tuples of the size of the first one, tuple_size
  int tuple_size = -1;
};

std::vector<ColumnVotes> SampleColumns(std::string_view data, std::size_t begin,
                                       std::size_t columns, std::size_t max_rows,
                                       std::size_t* sampled_bytes, std::size_t* sampled_rows) {
  std::vector<ColumnVotes> votes(columns);
  RecordScanner scanner(data, begin);
  std::vector<Field> raw;
  std::vector<Field> logical;
  RecordProblem problem = RecordProblem::kNone;
  std::size_t rows = 0;
  while (rows < max_rows && scanner.Next(&raw, &problem)) {
    if (IsBlankRecord(raw) || problem != RecordProblem::kNone) continue;
    JoinSpills(raw, &logical);
    if (logical.size() != columns) continue;
    ++rows;
    for (std::size_t c = 0; c < columns; ++c) {
      const std::string_view v = logical[c].view();
      if (Trim(v).empty()) continue;
      double value = 0.0;
      const NumberStatus status = ParseDoubleField(v, &value);
      if (status == NumberStatus::kOk || status == NumberStatus::kNonFinite) {
        ++votes[c].numbers;
      } else {
        ++votes[c].texts;
        if (IsSentence(v)) ++votes[c].sentences;
        if (v.find('$') != std::string_view::npos || v.find("GGA,") != std::string_view::npos) {
          ++votes[c].sentence_like;
        }
        double elements[kMaxTupleSize];
        const int size = ParseTuple(v, elements, kMaxTupleSize);
        if (size > 0 && votes[c].tuple_size < 0) votes[c].tuple_size = size;
        if (size > 0 && size == votes[c].tuple_size) ++votes[c].tuples;
      }
    }
  }
  *sampled_bytes = scanner.pos() - begin;
  *sampled_rows = rows;
  return votes;
}

// A tuple column when at least 90% of the non-empty sampled values are numeric tuples of the
// size of the first one.
bool IsTupleColumn(const ColumnVotes& votes) {
  return votes.tuples > 0 && votes.tuples * 10 >= 9 * (votes.numbers + votes.texts);
}

// Numeric when most non-empty sampled values are numbers (an all-empty column is numeric): a
// numeric column with a few bad values stays numeric and those rows are skipped and counted.
bool IsNumeric(const ColumnVotes& votes) {
  return votes.numbers >= votes.texts && (votes.numbers > 0 || votes.texts == 0);
}

// Finds where to split data[begin, end) for two threads: the first line end after the middle
// that is outside quotes (quote parity counted from `begin`). npos when there is none.
std::size_t FindSplit(std::string_view data, std::size_t begin) {
  const std::size_t mid = begin + (data.size() - begin) / 2;
  bool in_quotes = (csv::CountQuotes(data.data(), begin, mid) & 1) != 0;
  for (std::size_t p = mid; p < data.size(); ++p) {
    if (data[p] == '"') {
      in_quotes = !in_quotes;
    } else if (data[p] == '\n' && !in_quotes) {
      return p + 1;
    }
  }
  return std::string_view::npos;
}

void Append(Chunk* into, Chunk&& from) {
  for (std::size_t i = 0; i < into->numbers.size(); ++i) {
    into->numbers[i].insert(into->numbers[i].end(), from.numbers[i].begin(), from.numbers[i].end());
  }
  for (std::size_t i = 0; i < into->texts.size(); ++i) {
    into->texts[i].insert(into->texts[i].end(), std::make_move_iterator(from.texts[i].begin()),
                          std::make_move_iterator(from.texts[i].end()));
  }
  into->record_times.insert(into->record_times.end(), from.record_times.begin(),
                            from.record_times.end());
  into->skipped.Merge(from.skipped);
  for (auto& [kind, lines] : from.skip_lines) {
    std::vector<std::uint64_t>& target = into->skip_lines[kind];
    for (const std::uint64_t line : lines) {
      if (target.size() < kMaxLinesPerKind) target.push_back(line + into->newlines);
    }
  }
  into->newlines += from.newlines;
  into->end_pos = from.end_pos;
  into->rows += from.rows;
  into->rejoined_rows += from.rejoined_rows;
  for (const std::uint64_t line : from.tuple_mismatch_lines) {
    if (into->tuple_mismatch_lines.size() < kMaxLinesPerKind) {
      into->tuple_mismatch_lines.push_back(line + into->newlines - from.newlines);
    }
  }
  into->tuple_mismatches += from.tuple_mismatches;
}

// Parses data[begin, end) with one or two threads; the result is the same either way.
Chunk ParseRows(std::string_view data, std::size_t begin, const Plan& plan, int threads,
                std::size_t estimated_rows) {
  constexpr std::size_t kMinBytesForThreads = 1 << 21;
  Chunk first;
  const std::size_t split = threads >= 2 && data.size() - begin >= kMinBytesForThreads
                                ? FindSplit(data, begin)
                                : std::string_view::npos;
  if (split == std::string_view::npos || split >= data.size()) {
    ChunkParser(plan, &first).Parse(data, begin, data.size(), estimated_rows);
    return first;
  }
  Chunk second;
  std::thread worker(
      [&] { ChunkParser(plan, &second).Parse(data, split, data.size(), estimated_rows / 2 + 16); });
  // The first half reserves room for all rows, so appending the second never reallocates.
  ChunkParser(plan, &first).Parse(data, begin, split, estimated_rows + 16);
  worker.join();
  if (first.end_pos != split) {
    // The split was inside a record (stray quotes fooled the parity count): parse the rest
    // sequentially instead, so the result never depends on the threading.
    Chunk rest;
    ChunkParser(plan, &rest).Parse(data, first.end_pos, data.size(), estimated_rows / 2 + 16);
    Append(&first, std::move(rest));
    return first;
  }
  Append(&first, std::move(second));
  return first;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

bool LooksLikeCsv(std::string_view bytes) {
  if (bytes.empty() || FirstBinaryByte(bytes, 4096) != std::string_view::npos) return false;
  const std::string_view first_line = bytes.substr(0, bytes.find('\n'));
  return first_line.find(',') != std::string_view::npos;
}

LogContents ReadCsvFile(const std::string& path, const CsvReadOptions& options) {
  const FileBytes bytes(path);
  return ReadCsv(bytes.view(), options);
}

namespace {

// Throws for an empty file or binary data; returns the size of a UTF-8 byte order mark.
std::size_t CheckCsvText(const std::string& file, std::string_view data) {
  const std::size_t bom = StartsWith(data, "\xEF\xBB\xBF") ? 3 : 0;
  if (Trim(data.substr(bom)).find_first_not_of("\r\n") == std::string_view::npos) {
    throw FileError(file, "empty file, expected CSV text (a header row or data rows)");
  }
  const std::size_t binary = FirstBinaryByte(data, 1 << 16);
  if (binary != std::string_view::npos) {
    char byte[8];
    std::snprintf(byte, sizeof(byte), "0x%02x", static_cast<unsigned char>(data[binary]));
    throw FileErrorAtByte(file, binary,
                          std::string("binary data (byte ") + byte + "), expected CSV text");
  }
  return bom;
}

// What the first record says about the file.
struct Layout {
  bool header = false;
  bool bagpy = false;
  bool rostopic = false;
  std::vector<std::string> names;  // header names ("" when headerless), one per logical field
  std::size_t data_begin = 0;      // byte offset of the first data record
  std::uint64_t data_first_line = 1;
};

Layout ReadLayout(const std::string& file, std::string_view data, std::size_t bom) {
  RecordScanner scanner(data, bom);
  std::vector<Field> raw;
  std::vector<Field> first;
  RecordProblem problem = RecordProblem::kNone;
  Layout layout;
  while (true) {
    layout.data_begin = scanner.pos();
    layout.data_first_line = scanner.newlines() + 1;
    if (!scanner.Next(&raw, &problem)) {
      throw FileError(file, "empty file, expected CSV text (a header row or data rows)");
    }
    if (!IsBlankRecord(raw)) break;
  }
  if (problem == RecordProblem::kUnterminatedQuote) {
    throw FileErrorAtLine(file, layout.data_first_line, "unterminated quote in the first row");
  }
  JoinSpills(raw, &first);
  layout.header = IsHeader(first);
  layout.names.resize(first.size());
  if (!layout.header) return layout;
  for (std::size_t i = 0; i < first.size(); ++i) {
    layout.names[i] = std::string(Trim(Unescape(first[i])));
  }
  // The line after the header (which may end without a newline at the end of the file).
  const std::uint64_t next_line = std::max(scanner.newlines() + 1, layout.data_first_line + 1);
  if (scanner.pos() >= data.size()) {
    throw FileErrorAtLine(file, next_line, "no data rows after the header");
  }
  layout.data_begin = scanner.pos();
  layout.data_first_line = next_line;
  std::vector<std::string>& names = layout.names;
  layout.bagpy = names.front() == "Time";
  layout.rostopic = names.front() == "%time" ||
                    std::any_of(names.begin(), names.end(),
                                [](const std::string& n) { return StartsWith(n, "field."); });
  if (layout.rostopic) {
    layout.bagpy = false;
    for (std::string& name : names) {
      if (StartsWith(name, "field.")) name = RostopicArrayName(name.substr(6));
    }
  }
  return layout;
}

// Headerless: names a column whose sampled values are mostly sentences "sentence".
void NameSentenceColumns(const std::vector<ColumnVotes>& votes, std::vector<std::string>* names) {
  int sentences = 0;
  for (std::size_t c = 0; c < names->size(); ++c) {
    if (votes[c].sentences * 2 > votes[c].numbers + votes[c].texts) {
      (*names)[c] = sentences++ == 0 ? "sentence" : "sentence_" + std::to_string(c);
    }
  }
}

// `stored`: one flag per column (CsvReadOptions::select_columns), empty when every column is.
Plan MakePlan(const Layout& layout, const std::vector<std::string>& names,
              const std::vector<ColumnVotes>& votes, const std::vector<bool>& stored) {
  Plan plan;
  for (std::size_t c = 0; c < names.size(); ++c) {
    ColumnPlan column;
    column.name = names[c];
    if (layout.bagpy && c == 0 && names[c] == "Time") {
      column.role = Role::kRecordSeconds;
    } else if (layout.rostopic && names[c] == "%time") {
      column.role = Role::kRecordNanos;
    } else if (layout.rostopic && LastComponent(names[c]) == "stamp" && IsNumeric(votes[c])) {
      column.role = Role::kStampNanos;
    } else if (IsTupleColumn(votes[c])) {
      column.role = Role::kTuple;
      column.tuple_size = votes[c].tuple_size;
    } else {
      column.role = IsNumeric(votes[c]) ? Role::kNumber : Role::kText;
    }
    if (column.role == Role::kRecordSeconds || column.role == Role::kRecordNanos) {
      if (plan.has_record_time) column.role = Role::kNumber;  // a second time column: keep it
      plan.has_record_time = true;
    }
    column.stored = stored.empty() || stored[c] || column.role == Role::kRecordSeconds ||
                    column.role == Role::kRecordNanos;
    plan.columns.push_back(column);
  }
  // Slots: the stored columns first, then those read past.
  for (const bool stored_pass : {true, false}) {
    std::size_t& numeric = stored_pass ? plan.numeric_slots : plan.numeric_slots_read_past;
    std::size_t& text = stored_pass ? plan.text_slots : plan.text_slots_read_past;
    const std::size_t numeric_base = stored_pass ? 0 : plan.numeric_slots;
    const std::size_t text_base = stored_pass ? 0 : plan.text_slots;
    for (ColumnPlan& column : plan.columns) {
      if (column.stored != stored_pass) continue;
      if (column.role == Role::kNumber || column.role == Role::kStampNanos ||
          column.role == Role::kTuple) {
        column.slot = numeric_base + numeric;
        numeric += column.role == Role::kStampNanos ? 2
                   : column.role == Role::kTuple    ? static_cast<std::size_t>(column.tuple_size)
                                                    : 1;
      } else if (column.role == Role::kText) {
        column.slot = text_base + text++;
      }
    }
  }
  return plan;
}

// The names a column gives the table (a tuple one per element, a one-column stamp two).
std::vector<std::string> TableNames(const ColumnPlan& column) {
  switch (column.role) {
    case Role::kStampNanos:
      return {column.name + ".secs", column.name + ".nsecs"};
    case Role::kTuple: {
      std::vector<std::string> names;
      for (int i = 0; i < column.tuple_size; ++i) {
        names.push_back(column.name + "[" + std::to_string(i) + "]");
      }
      return names;
    }
    case Role::kRecordSeconds:
    case Role::kRecordNanos:
      return {};
    case Role::kNumber:
    case Role::kText:
      break;
  }
  return {column.name};
}

MessageTable BuildTable(const std::string& file, const Plan& plan, Chunk* rows) {
  MessageTable table;
  table.source_file = file;
  table.topic = FileStem(file);
  table.record_time_ns = std::move(rows->record_times);
  const auto add = [&table](const std::string& name, Column::Kind kind) -> Column& {
    Column& out = table.columns.emplace_back();
    out.name = name;
    out.kind = kind;
    return out;
  };
  for (const ColumnPlan& column : plan.columns) {
    if (!column.stored) {
      for (std::string& name : TableNames(column)) table.unread_columns.push_back(std::move(name));
      continue;
    }
    switch (column.role) {
      case Role::kNumber:
        add(column.name, Column::Kind::kNumber).numbers = std::move(rows->numbers[column.slot]);
        break;
      case Role::kStampNanos:
        add(column.name + ".secs", Column::Kind::kNumber).numbers =
            std::move(rows->numbers[column.slot]);
        add(column.name + ".nsecs", Column::Kind::kNumber).numbers =
            std::move(rows->numbers[column.slot + 1]);
        break;
      case Role::kText:
        add(column.name, Column::Kind::kText).texts = std::move(rows->texts[column.slot]);
        break;
      case Role::kTuple:
        for (int i = 0; i < column.tuple_size; ++i) {
          add(column.name + "[" + std::to_string(i) + "]", Column::Kind::kNumber).numbers =
              std::move(rows->numbers[column.slot + static_cast<std::size_t>(i)]);
        }
        break;
      case Role::kRecordSeconds:
      case Role::kRecordNanos:
        break;
    }
  }
  return table;
}

// Warnings: what was detected and done, and every skip kind with its first lines.
void Report(const std::string& file, const Layout& layout, const std::vector<std::string>& names,
            const std::vector<std::string>& renames, const ColumnMap& map, const Chunk& rows,
            std::vector<Warning>* warnings) {
  if (!layout.header) {
    const bool sentence = std::find(names.begin(), names.end(), "sentence") != names.end();
    warnings->push_back({"csv-headerless", file +
                                               ": no header row (the first row is data): "
                                               "columns named col0..col" +
                                               std::to_string(names.size() - 1) +
                                               (sentence ? ", raw sentences in 'sentence'" : "")});
  }
  if (rows.rejoined_rows > 0) {
    warnings->push_back(
        {"csv-sentence-rejoined", file + ": " + std::to_string(rows.rejoined_rows) +
                                      " rows had an unquoted raw sentence spread over several "
                                      "fields: re-joined into one text column"});
  }
  if (rows.tuple_mismatches > 0) {
    std::vector<std::uint64_t> lines = rows.tuple_mismatch_lines;
    for (std::uint64_t& line : lines) line += layout.data_first_line;
    warnings->push_back({"csv-tuple-mismatch",
                         file + ": " + std::to_string(rows.tuple_mismatches) +
                             " rows had a tuple that was not numbers of the column's size: its "
                             "elements are NaN (" +
                             JoinLines(lines, rows.tuple_mismatches) + ")"});
  }
  if (!renames.empty()) {
    warnings->push_back(
        {"csv-column-map", file + ": column map " + map.source + " renamed " + Join(renames)});
  } else if (!map.empty()) {
    warnings->push_back({"csv-column-map-unused", file + ": no column of the column map " +
                                                      map.source + " is in this file"});
  }
  if (rows.skipped.Total() > 0) {
    std::string message = file + ": skipped " + std::to_string(rows.skipped.Total()) + " of " +
                          std::to_string(rows.skipped.Total() + rows.rows) + " rows:";
    bool first_kind = true;
    for (const auto& [kind, count] : rows.skipped.counts()) {
      std::vector<std::uint64_t> lines = rows.skip_lines.at(kind);
      for (std::uint64_t& line : lines) line += layout.data_first_line;
      message += std::string(first_kind ? " " : "; ") + std::to_string(count) + " " + kind + " (" +
                 JoinLines(lines, count) + ")";
      first_kind = false;
    }
    warnings->push_back({"csv-skipped-rows", message});
  }
}

}  // namespace

LogContents ReadCsv(const ByteView& input, const CsvReadOptions& options) {
  const std::string& file = input.name;
  const std::string_view data = input.bytes;
  const Layout layout = ReadLayout(file, data, CheckCsvText(file, data));

  std::size_t sampled_bytes = 0;
  std::size_t sampled_rows = 0;
  const std::vector<ColumnVotes> votes = SampleColumns(data, layout.data_begin, layout.names.size(),
                                                       256, &sampled_bytes, &sampled_rows);
  std::vector<std::string> names = layout.names;
  if (!layout.header) NameSentenceColumns(votes, &names);
  MakeNamesUnique(&names);
  const std::vector<std::string> renames = options.column_map.empty()
                                               ? std::vector<std::string>()
                                               : ApplyColumnMap(options.column_map, file, &names);
  std::vector<bool> stored;
  if (options.select_columns) {
    std::vector<CsvColumnSketch> sketches(names.size());
    for (std::size_t c = 0; c < names.size(); ++c) {
      sketches[c].name = names[c];
      sketches[c].text = !IsNumeric(votes[c]) && !IsTupleColumn(votes[c]);
      sketches[c].sentence_like = votes[c].sentence_like > 0;
    }
    stored = options.select_columns(sketches);
    if (stored.size() != names.size()) {
      throw Error(file + ": the column selection gave " + std::to_string(stored.size()) +
                  " flags for " + std::to_string(names.size()) + " columns");
    }
  }
  const Plan plan = MakePlan(layout, names, votes, stored);

  // Reserve for the rows the sample's bytes per row predict (+2 %), but never for more rows than
  // the data can hold: a row of N fields takes at least N bytes (N - 1 separators and a newline),
  // so a header of many fields over short lines cannot reserve more than the file holds.
  const double min_bytes_per_row = static_cast<double>(std::max<std::size_t>(names.size(), 1));
  const double bytes_per_row =
      std::max(min_bytes_per_row, sampled_rows > 0 ? static_cast<double>(sampled_bytes) /
                                                         static_cast<double>(sampled_rows)
                                                   : 64.0);
  const std::size_t estimated_rows = static_cast<std::size_t>(
      static_cast<double>(data.size() - layout.data_begin) / bytes_per_row * 1.02 + 16.0);
  Chunk rows = ParseRows(data, layout.data_begin, plan, options.threads, estimated_rows);

  LogContents contents;
  contents.files.push_back(file);
  contents.format = layout.rostopic ? "rostopic-csv" : layout.bagpy ? "bagpy-csv" : "csv";
  Report(file, layout, names, renames, options.column_map, rows, &contents.warnings);
  if (rows.rows == 0) {
    std::string why;
    for (const Warning& w : contents.warnings) {
      if (w.code == "csv-skipped-rows") why = " (" + w.message + ")";
    }
    throw FileErrorAtLine(file, layout.data_first_line, "no valid data rows" + why);
  }
  contents.tables.push_back(BuildTable(file, plan, &rows));
  contents.skipped = std::move(rows.skipped);
  return contents;
}

}  // namespace nav
