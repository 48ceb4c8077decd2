// The record layer of the CSV reader (csv.h): fields as views into the file's bytes, and the
// re-joining of values that spill unquoted over several fields (raw sentences, tuples). Internal
// to nav/io: csv.cc builds tables from these records.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace nav::csv {

// Records: fields as views into the file's bytes (RFC 4180 quoting, CRLF or LF line endings).

struct Field {
  const char* begin = nullptr;
  std::size_t size = 0;
  bool quoted = false;   // was in quotes; the view excludes them
  bool escaped = false;  // holds "" that must be unescaped to "
  std::string_view view() const { return {begin, size}; }
};

enum class RecordProblem { kNone, kUnterminatedQuote, kMalformedQuote };

// Position of the first ',' or '\n' in data[pos, end), or end. Eight bytes at a time: for
// w ^ 0x2C2C..., a byte equal to ',' becomes zero, and (x - 0x0101...) & ~x & 0x8080... sets
// the high bit of the lowest zero byte exactly (bits above it may be spurious, so only the
// lowest set bit, found by counting trailing zeros on a little-endian load, is used).
inline std::size_t FindCommaOrNewline(const char* data, std::size_t pos, std::size_t end) {
#if defined(__SSE2__)
  // Sixteen bytes at a time: the byte mask of the ',' and '\n' lanes, lowest set bit first.
  const __m128i commas = _mm_set1_epi8(',');
  const __m128i newlines = _mm_set1_epi8('\n');
  while (pos + 16 <= end) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + pos));
    const int hits = _mm_movemask_epi8(
        _mm_or_si128(_mm_cmpeq_epi8(bytes, commas), _mm_cmpeq_epi8(bytes, newlines)));
    if (hits != 0)
      return pos + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(hits)));
    pos += 16;
  }
#endif
#if defined(__GNUC__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  constexpr std::uint64_t kOnes = 0x0101010101010101ULL;
  constexpr std::uint64_t kHighs = 0x8080808080808080ULL;
  while (pos + 8 <= end) {
    std::uint64_t word;
    std::memcpy(&word, data + pos, 8);
    const std::uint64_t comma = word ^ (kOnes * static_cast<std::uint64_t>(','));
    const std::uint64_t newline = word ^ (kOnes * static_cast<std::uint64_t>('\n'));
    const std::uint64_t hits =
        ((comma - kOnes) & ~comma & kHighs) | ((newline - kOnes) & ~newline & kHighs);
    if (hits != 0) return pos + static_cast<std::size_t>(__builtin_ctzll(hits) >> 3);
    pos += 8;
  }
#endif
  while (pos < end && data[pos] != ',' && data[pos] != '\n') ++pos;
  return pos;
}

// Number of '"' in data[begin, end). Sixteen bytes at a time: each lane of a byte accumulator
// counts its '"' (a compare gives -1, subtracted), summed every 255 blocks before a lane could
// overflow (std::count widens every byte's comparison to a 64-bit sum).
inline std::size_t CountQuotes(const char* data, std::size_t begin, std::size_t end) {
  std::size_t count = 0;
  std::size_t pos = begin;
#if defined(__SSE2__)
  const __m128i quotes = _mm_set1_epi8('"');
  while (pos + 16 <= end) {
    __m128i lanes = _mm_setzero_si128();
    for (int block = 0; block < 255 && pos + 16 <= end; ++block, pos += 16) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + pos));
      lanes = _mm_sub_epi8(lanes, _mm_cmpeq_epi8(bytes, quotes));
    }
    const __m128i sums = _mm_sad_epu8(lanes, _mm_setzero_si128());  // two 64-bit lane sums
    count += static_cast<std::size_t>(_mm_cvtsi128_si64(sums)) +
             static_cast<std::size_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(sums, sums)));
  }
#endif
  for (; pos < end; ++pos) count += data[pos] == '"';
  return count;
}

// Number of '\n' in data[begin, end): memchr from one to the next (quoted fields seldom hold one).
inline std::uint64_t CountNewlines(const char* data, std::size_t begin, std::size_t end) {
  std::uint64_t count = 0;
  const char* p = data + begin;
  const char* const stop = data + end;
  while (p < stop) {
    const void* hit = std::memchr(p, '\n', static_cast<std::size_t>(stop - p));
    if (hit == nullptr) break;
    ++count;
    p = static_cast<const char*>(hit) + 1;
  }
  return count;
}

// Reads records from data[pos, end): a record may extend past `end` only when the caller's end
// is a split point and the record started before it.
class RecordScanner {
 public:
  RecordScanner(std::string_view data, std::size_t pos) : data_(data), pos_(pos) {}

  // Reads the next record into `fields`; false at the end of the data.
  bool Next(std::vector<Field>* fields, RecordProblem* problem) {
    fields->clear();
    *problem = RecordProblem::kNone;
    if (pos_ >= data_.size()) return false;
    const char* data = data_.data();
    const std::size_t end = data_.size();
    while (true) {
      // Filled in place: building a Field on the stack and copying it costs a store-forwarding
      // stall per field.
      Field& field = fields->emplace_back();
      if (data[pos_] == '"') {
        ReadQuoted(&field, problem);
      } else {
        const std::size_t start = pos_;
        pos_ = FindCommaOrNewline(data, pos_, end);
        std::size_t stop = pos_;
        if (stop > start && data[stop - 1] == '\r') --stop;
        field.begin = data + start;
        field.size = stop - start;
      }
      if (pos_ >= end) return true;
      if (data[pos_] == ',') {
        ++pos_;
        if (pos_ >= end) {
          fields->push_back(Field{data + end, 0, false, false});
          return true;
        }
        continue;
      }
      if (data[pos_] == '\r') ++pos_;
      if (pos_ < end && data[pos_] == '\n') {
        ++pos_;
        ++newlines_;
      }
      return true;
    }
  }

  std::size_t pos() const { return pos_; }
  std::uint64_t newlines() const { return newlines_; }

 private:
  void ReadQuoted(Field* field, RecordProblem* problem) {
    const char* data = data_.data();
    const std::size_t end = data_.size();
    const std::size_t start = pos_ + 1;
    std::size_t quote = start;
    field->quoted = true;
    while (true) {
      const void* hit = quote < end ? std::memchr(data + quote, '"', end - quote) : nullptr;
      if (hit == nullptr) {
        // No closing quote in the rest of the file: the record ends at its line end, so the
        // lines after it are still read.
        *problem = RecordProblem::kUnterminatedQuote;
        const void* newline = std::memchr(data + start, '\n', end - start);
        const std::size_t stop =
            newline == nullptr ? end
                               : static_cast<std::size_t>(static_cast<const char*>(newline) - data);
        field->begin = data + start;
        field->size = stop - start;
        pos_ = stop;
        return;
      }
      quote = static_cast<std::size_t>(static_cast<const char*>(hit) - data);
      if (quote + 1 < end && data[quote + 1] == '"') {
        field->escaped = true;
        quote += 2;
        continue;
      }
      break;
    }
    field->begin = data + start;
    field->size = quote - start;
    newlines_ += CountNewlines(data, start, quote);
    pos_ = quote + 1;
    const bool delimiter_follows =
        pos_ >= end || data[pos_] == ',' || data[pos_] == '\n' || data[pos_] == '\r';
    if (!delimiter_follows) {
      *problem = RecordProblem::kMalformedQuote;
      while (pos_ < end && data[pos_] != ',' && data[pos_] != '\n') ++pos_;
    }
  }

  std::string_view data_;
  std::size_t pos_;
  std::uint64_t newlines_ = 0;
};

// Whether records hold NUL bytes, for records met in file order: one memchr per 1 MiB window
// (not one per record), searched again only when a record passes the window or a NUL.
class NulFinder {
 public:
  explicit NulFinder(std::string_view data) : data_(data) {}
  // True when data[begin, end) holds a NUL byte.
  bool Any(std::size_t begin, std::size_t end);

 private:
  static constexpr std::size_t kWindow = 1 << 20;
  std::string_view data_;
  std::size_t from_ = 1, to_ = 0;  // searched window [from_, to_) (empty at first)
  std::size_t nul_ = 0;            // its first NUL, or to_ when none
};

// A record of one empty unquoted field (a blank line).
bool IsBlankRecord(const std::vector<Field>& fields);

// The field's text with "" unescaped to ".
std::string Unescape(const Field& field);

// "$VNYMR...", "b'$VNYMR...", "b\"$VNYMR..." (a Python bytes repr), optionally after spaces.
bool IsSentence(std::string_view value);

bool OpensTuple(std::string_view v);
bool ClosesTuple(std::string_view v);

// Logical fields of a record: an unquoted sentence runs to the field holding its checksum '*',
// at most over its known field count (else to the last unquoted field of the record); an unquoted
// "(a, b, ...)" or "[a b ...]" runs to the field that closes it. Returns the number of re-joined
// sentences.
int JoinSpills(const std::vector<Field>& raw, std::vector<Field>* logical);

// Whether a record may hold a spilled value: an unquoted field starting like a sentence or a
// tuple ('$', 'b', '(', '[', or a space or tab before one). Records without one are their own
// logical fields, and JoinSpills (a copy of every field) can be skipped.
inline bool MaySpill(const std::vector<Field>& raw) {
  for (const Field& f : raw) {
    if (f.quoted || f.size == 0) continue;
    const char c = f.begin[0];
    if (c == '$' || c == 'b' || c == '(' || c == '[' || c == ' ' || c == '\t') return true;
  }
  return false;
}

// Elements of a numeric tuple "(0.0, 1e-3, ...)" or numpy's "[0. 0. 0.]" (separated by commas
// and/or spaces) into out[0..max); returns their number, or -1 when `value` is not such a tuple
// or has more than `max` elements. "nan" / "inf" elements are NaN / inf.
constexpr int kMaxTupleSize = 64;
int ParseTuple(std::string_view value, double* out, int max);

}  // namespace nav::csv
