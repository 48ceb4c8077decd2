// Errors. File-level problems throw nav::Error naming the file, the position (byte offset or
// line) and what was expected; record-level problems are skipped and counted (SkipCounts).
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>

namespace nav {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// "FILE: at byte OFFSET: WHAT" / "FILE: line N: WHAT".
Error FileErrorAtByte(const std::string& file, std::uint64_t byte_offset, const std::string& what);
Error FileErrorAtLine(const std::string& file, std::uint64_t line, const std::string& what);
Error FileError(const std::string& file, const std::string& what);

// Counts of skipped records by kind ("bad checksum", "non-finite field", ...). Ordered so that
// reports are deterministic.
class SkipCounts {
 public:
  void Add(const std::string& kind, std::uint64_t count = 1) { counts_[kind] += count; }
  void Merge(const SkipCounts& other) {
    for (const auto& [kind, count] : other.counts_) counts_[kind] += count;
  }
  std::uint64_t Total() const {
    std::uint64_t total = 0;
    for (const auto& entry : counts_) total += entry.second;
    return total;
  }
  std::uint64_t Count(const std::string& kind) const {
    auto it = counts_.find(kind);
    return it == counts_.end() ? 0 : it->second;
  }
  const std::map<std::string, std::uint64_t>& counts() const { return counts_; }

 private:
  std::map<std::string, std::uint64_t> counts_;
};

}  // namespace nav
