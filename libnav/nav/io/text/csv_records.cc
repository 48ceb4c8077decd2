#include "nav/io/text/csv_records.h"

#include <algorithm>
#include <limits>

#include "nav/core/strings.h"
#include "nav/io/text/text_fields.h"

namespace nav::csv {

bool NulFinder::Any(std::size_t begin, std::size_t end) {
  if (begin < from_ || end > to_ || nul_ < begin) {
    from_ = begin;
    to_ = std::min(data_.size(), std::max(end, begin + kWindow));
    const void* nul = std::memchr(data_.data() + from_, '\0', to_ - from_);
    nul_ = nul == nullptr ? to_
                          : static_cast<std::size_t>(static_cast<const char*>(nul) - data_.data());
  }
  return nul_ < end;
}

bool IsBlankRecord(const std::vector<Field>& fields) {
  return fields.size() == 1 && !fields[0].quoted && Trim(fields[0].view()).empty();
}

std::string Unescape(const Field& field) {
  if (!field.escaped) return std::string(field.view());
  std::string out;
  out.reserve(field.size);
  for (std::size_t i = 0; i < field.size; ++i) {
    out.push_back(field.begin[i]);
    if (field.begin[i] == '"' && i + 1 < field.size && field.begin[i + 1] == '"') ++i;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Re-joining values that spill unquoted over several fields: raw sentences and tuples.

namespace {

bool IsAlnum(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

// "$VNYMR...", "b'$VNYMR...", "b\"$VNYMR..." (a Python bytes repr), optionally after spaces.
std::size_t SentenceStart(std::string_view value) {
  value = Trim(value);
  std::size_t at = 0;
  if (value.size() > 2 && value[0] == 'b' && (value[1] == '\'' || value[1] == '"')) at = 2;
  if (value.size() > at + 1 && value[at] == '$' && IsAlnum(value[at + 1])) return at;
  return std::string_view::npos;
}

// Number of comma-separated fields, tag included, of the sentences we know; 0 otherwise.
std::size_t KnownSentenceFields(std::string_view value) {
  const std::size_t at = SentenceStart(value);
  const std::string_view tag = value.substr(at + 1, 5);
  if (tag == "VNYMR") return 13;
  if (tag.size() == 5 && tag.substr(2) == "GGA") return 15;
  return 0;
}

}  // namespace

bool IsSentence(std::string_view value) { return SentenceStart(value) != std::string_view::npos; }

bool OpensTuple(std::string_view v) { return !v.empty() && (v.front() == '(' || v.front() == '['); }

bool ClosesTuple(std::string_view v) {
  v = Trim(v);
  return !v.empty() && (v.back() == ')' || v.back() == ']');
}

int JoinSpills(const std::vector<Field>& raw, std::vector<Field>* logical) {
  logical->clear();
  int joined_sentences = 0;
  const std::size_t n = raw.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Field& f = raw[i];
    // Fast path: only unquoted fields starting like a sentence or a tuple can spill.
    const char c = f.size > 0 ? f.begin[0] : '\0';
    if (f.quoted || (c != '$' && c != 'b' && c != '(' && c != '[' && c != ' ' && c != '\t')) {
      logical->push_back(f);
      continue;
    }
    std::size_t last = i;
    if (IsSentence(f.view())) {
      // The sentence can cover the unquoted fields from i to `limit` (at most its known count).
      std::size_t limit = i;
      while (limit + 1 < n && !raw[limit + 1].quoted) ++limit;
      const std::size_t known = KnownSentenceFields(f.view());
      if (known > 0) limit = std::min(i + known - 1, limit);
      last = i;
      while (last < limit && raw[last].view().find('*') == std::string_view::npos) ++last;
      if (last > i) ++joined_sentences;
    } else if (OpensTuple(Trim(f.view())) && !ClosesTuple(f.view())) {
      std::size_t k = i + 1;
      while (k < n && !raw[k].quoted && !ClosesTuple(raw[k].view())) ++k;
      if (k < n && !raw[k].quoted) last = k;
    }
    if (last == i) {
      logical->push_back(f);
    } else {
      Field merged;
      merged.begin = f.begin;
      merged.size = static_cast<std::size_t>(raw[last].begin + raw[last].size - f.begin);
      logical->push_back(merged);
      i = last;
    }
  }
  return joined_sentences;
}

int ParseTuple(std::string_view value, double* out, int max) {
  value = Trim(value);
  if (value.size() < 2) return -1;
  const char close = value.front() == '(' ? ')' : value.front() == '[' ? ']' : '\0';
  if (close == '\0' || value.back() != close) return -1;
  value = value.substr(1, value.size() - 2);
  int count = 0;
  std::size_t pos = 0;
  while (true) {
    while (pos < value.size() && (value[pos] == ' ' || value[pos] == '\t')) ++pos;
    if (pos >= value.size()) break;
    std::size_t end = pos;
    while (end < value.size() && value[end] != ',' && value[end] != ' ' && value[end] != '\t') {
      ++end;
    }
    if (count == max) return -1;
    double element = std::numeric_limits<double>::quiet_NaN();
    const NumberStatus status = ParseDoubleField(value.substr(pos, end - pos), &element);
    if (status == NumberStatus::kNonNumeric || status == NumberStatus::kEmpty) return -1;
    out[count++] = element;  // NaN when it overflowed
    pos = end;
    while (pos < value.size() && (value[pos] == ' ' || value[pos] == '\t')) ++pos;
    if (pos < value.size() && value[pos] == ',') ++pos;
  }
  return count;
}

}  // namespace nav::csv
