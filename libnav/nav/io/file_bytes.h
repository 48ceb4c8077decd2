// Read-only bytes of a file (memory-mapped) or of a buffer held in memory (e.g. a zip member).
// Readers take a ByteView so that the same code reads files and in-memory data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace nav {

// A named, contiguous, read-only byte range. `name` is what errors report (the file path, or
// "archive.zip:member.bag").
struct ByteView {
  std::string name;
  std::string_view bytes;
};

// Owns the bytes of a file: memory-mapped when possible. Throws nav::Error when the file cannot be
// opened (the message names the file and the system's reason).
class FileBytes {
 public:
  explicit FileBytes(const std::string& path);
  // Takes ownership of in-memory bytes under a display name.
  FileBytes(std::string name, std::string contents);
  ~FileBytes();
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  ByteView view() const { return {name_, bytes_}; }
  const std::string& name() const { return name_; }
  std::string_view bytes() const { return bytes_; }

 private:
  std::string name_;
  std::string_view bytes_;
  void* mapping_ = nullptr;
  std::size_t mapping_size_ = 0;
  std::string owned_;
};

}  // namespace nav
