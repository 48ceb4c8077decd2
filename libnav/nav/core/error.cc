#include "nav/core/error.h"

namespace nav {

Error FileErrorAtByte(const std::string& file, std::uint64_t byte_offset, const std::string& what) {
  return Error(file + ": at byte " + std::to_string(byte_offset) + ": " + what);
}

Error FileErrorAtLine(const std::string& file, std::uint64_t line, const std::string& what) {
  return Error(file + ": line " + std::to_string(line) + ": " + what);
}

Error FileError(const std::string& file, const std::string& what) {
  return Error(file + ": " + what);
}

}  // namespace nav
