#include "nav/io/file_bytes.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "nav/core/error.h"

namespace nav {

FileBytes::FileBytes(const std::string& path) : name_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    const int saved = errno;
    ::close(fd);
    throw FileError(path, std::string("cannot stat: ") + std::strerror(saved));
  }
  if (S_ISDIR(info.st_mode)) {
    ::close(fd);
    throw FileError(path, "is a directory, expected a file");
  }
  mapping_size_ = static_cast<std::size_t>(info.st_size);
  if (mapping_size_ > 0) {
    mapping_ = ::mmap(nullptr, mapping_size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (mapping_ == MAP_FAILED) {
      const int saved = errno;
      mapping_ = nullptr;
      ::close(fd);
      throw FileError(path, std::string("cannot map: ") + std::strerror(saved));
    }
    ::madvise(mapping_, mapping_size_, MADV_SEQUENTIAL);
    bytes_ = std::string_view(static_cast<const char*>(mapping_), mapping_size_);
  }
  ::close(fd);
}

FileBytes::FileBytes(std::string name, std::string contents)
    : name_(std::move(name)), owned_(std::move(contents)) {
  bytes_ = owned_;
}

FileBytes::~FileBytes() {
  if (mapping_ != nullptr) ::munmap(mapping_, mapping_size_);
}

}  // namespace nav
