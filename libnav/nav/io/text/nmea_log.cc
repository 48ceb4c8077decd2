#include "nav/io/text/nmea_log.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <vector>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/text/nmea.h"
#include "nav/io/text/text_fields.h"

namespace nav {
namespace {

constexpr std::size_t kMaxLinesPerKind = 5;

struct Line {
  std::string_view text;
  std::uint64_t number = 0;  // 1-based
};

// The text before the sentence, without the separator and a bytes-repr opening ("b'"):
// "1678937272.738 " -> "1678937272.738", "12.5,b'" -> "12.5".
std::string_view TimestampPrefix(std::string_view prefix) {
  if (!prefix.empty() && (prefix.back() == '\'' || prefix.back() == '"')) {
    prefix.remove_suffix(1);
    if (!prefix.empty() && prefix.back() == 'b') prefix.remove_suffix(1);
  }
  while (!prefix.empty() && (prefix.back() == ' ' || prefix.back() == '\t' ||
                             prefix.back() == ',' || prefix.back() == ';')) {
    prefix.remove_suffix(1);
  }
  return Trim(prefix);
}

// Unix seconds ("1678937272.738") or ISO-8601.
std::optional<TimeNs> ParseTimestamp(std::string_view text) {
  if (std::optional<TimeNs> t = ParseIso8601ToNanos(text)) return t;
  return ParseSecondsToNanos(text);
}

// The next line of `data` from *pos (LF or CRLF), without its line ending.
bool NextLine(std::string_view data, std::size_t* pos, std::uint64_t* number, Line* line) {
  if (*pos >= data.size()) return false;
  std::size_t end = data.find('\n', *pos);
  if (end == std::string_view::npos) end = data.size();
  std::string_view text = data.substr(*pos, end - *pos);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  *pos = end + 1;
  ++*number;
  line->text = text;
  line->number = *number;
  return true;
}

bool IsIgnorable(std::string_view text) {
  text = Trim(text);
  return text.empty() || text.front() == '#';
}

}  // namespace

LogContents ReadNmeaLog(const ByteView& input) {
  const std::string& file = input.name;
  const std::string_view data = input.bytes;
  if (Trim(data).find_first_not_of("\r\n") == std::string_view::npos) {
    throw FileError(file, "empty file, expected NMEA sentences, one a line");
  }
  for (std::size_t i = 0; i < std::min<std::size_t>(data.size(), 1 << 16); ++i) {
    const unsigned char c = static_cast<unsigned char>(data[i]);
    if ((c < 0x20 && c != '\t' && c != '\r' && c != '\n') || c == 0x7f) {
      char byte[8];
      std::snprintf(byte, sizeof(byte), "0x%02x", c);
      throw FileErrorAtByte(
          file, i,
          std::string("binary data (byte ") + byte + "), expected NMEA text (one sentence a line)");
    }
  }

  LogContents contents;
  contents.files.push_back(file);
  contents.format = "nmea-text";
  std::map<std::string, std::size_t> table_of_tag;
  std::map<std::string, std::vector<std::uint64_t>> skip_lines;
  const auto skip = [&](const char* kind, std::uint64_t line) {
    contents.skipped.Add(kind);
    std::vector<std::uint64_t>& lines = skip_lines[kind];
    if (lines.size() < kMaxLinesPerKind) lines.push_back(line);
  };
  std::optional<bool> timestamped;  // decided by the first sentence line
  std::size_t pos = 0;
  std::uint64_t number = 0;
  Line line;
  std::size_t sentences = 0;
  while (NextLine(data, &pos, &number, &line)) {
    if (IsIgnorable(line.text)) continue;
    SentenceSpan span;
    const NmeaStatus status = FindSentence(line.text, &span);
    if (status == NmeaStatus::kNoSentence) {
      skip("no sentence", line.number);
      continue;
    }
    const std::size_t start = static_cast<std::size_t>(span.body.data() - 1 - line.text.data());
    const std::string_view prefix = TimestampPrefix(line.text.substr(0, start));
    std::optional<TimeNs> time;
    if (!prefix.empty()) {
      time = ParseTimestamp(prefix);
      if (!time) {
        skip("bad timestamp", line.number);
        continue;
      }
    }
    if (!timestamped) timestamped = time.has_value();
    if (*timestamped && !time) {
      skip("missing timestamp", line.number);
      continue;
    }
    if (!*timestamped && time) {
      skip("unexpected timestamp", line.number);
      continue;
    }
    // Keep each sentence of the line (usually one; loggers that lost a line ending glue
    // several) with the line's time. The parser verifies them; a sentence that is not well
    // delimited is kept with the rest of the line, so the assembler's parser reports it.
    NmeaStatus found = status;
    std::string_view rest = line.text.substr(start);
    while (found != NmeaStatus::kNoSentence) {
      const bool delimited = found == NmeaStatus::kOk || found == NmeaStatus::kBadChecksum;
      const std::string_view sentence = delimited ? span.sentence : Trim(rest);
      const std::string tag(span.tag);
      auto [it, inserted] = table_of_tag.emplace(tag, contents.tables.size());
      if (inserted) {
        MessageTable table;
        table.source_file = file;
        table.topic = tag;
        table.message_type = "$" + tag;
        table.columns.push_back(Column{"sentence", Column::Kind::kText, {}, {}});
        contents.tables.push_back(std::move(table));
      }
      MessageTable& table = contents.tables[it->second];
      table.columns.front().texts.emplace_back(sentence);
      if (time) table.record_time_ns.push_back(*time);
      ++sentences;
      if (!delimited) break;
      rest = rest.substr(
          static_cast<std::size_t>(span.sentence.data() + span.sentence.size() - rest.data()));
      found = FindSentence(rest, &span);
    }
  }
  if (contents.skipped.Total() > 0) {
    std::string message =
        file + ": skipped " + std::to_string(contents.skipped.Total()) + " lines:";
    bool first = true;
    for (const auto& [kind, count] : contents.skipped.counts()) {
      message += std::string(first ? " " : "; ") + std::to_string(count) + " " + kind + " (line";
      const std::vector<std::uint64_t>& lines = skip_lines[kind];
      message += lines.size() > 1 ? "s " : " ";
      for (std::size_t i = 0; i < lines.size(); ++i) {
        message += (i ? ", " : "") + std::to_string(lines[i]);
      }
      message += count > lines.size() ? ", ...)" : ")";
      first = false;
    }
    contents.warnings.push_back({"nmea-skipped-lines", message});
  }
  if (sentences == 0) {
    throw FileError(
        file, "no NMEA sentence ('$' + tag) on any line" +
                  (contents.warnings.empty() ? std::string()
                                             : " (" + contents.warnings.back().message + ")"));
  }
  return contents;
}

LogContents ReadNmeaLogFile(const std::string& path) {
  const FileBytes bytes(path);
  return ReadNmeaLog(bytes.view());
}

bool LooksLikeNmeaLog(std::string_view bytes) {
  std::size_t pos = 0;
  std::uint64_t number = 0;
  Line line;
  int checked = 0;
  while (checked < 5 && NextLine(bytes.substr(0, std::min<std::size_t>(bytes.size(), 8192)), &pos,
                                 &number, &line)) {
    if (IsIgnorable(line.text)) continue;
    SentenceSpan span;
    if (FindSentence(line.text, &span) == NmeaStatus::kNoSentence) return false;
    const std::size_t start = static_cast<std::size_t>(span.body.data() - 1 - line.text.data());
    const std::string_view prefix = TimestampPrefix(line.text.substr(0, start));
    if (!prefix.empty() && !ParseTimestamp(prefix)) return false;
    ++checked;
  }
  return checked > 0;
}

}  // namespace nav
