#include "nav/io/archives/zip_archive.h"

#include <zip.h>

#include "nav/core/error.h"

namespace nav {
namespace {

// Deflate cannot expand data by more than about 1032:1: a larger claimed size is refused before
// anything is read.
constexpr std::uint64_t kMaxDeflateRatio = 1032;
constexpr std::size_t kReadChunk = 1 << 20;

struct ArchiveCloser {
  void operator()(zip_t* archive) const { zip_discard(archive); }
};
struct FileCloser {
  void operator()(zip_file_t* file) const { zip_fclose(file); }
};
using Archive = std::unique_ptr<zip_t, ArchiveCloser>;
using MemberFile = std::unique_ptr<zip_file_t, FileCloser>;

std::string Message(zip_error_t* error) {
  const std::string message = zip_error_strerror(error);
  zip_error_fini(error);
  return message;
}

// The archive in `zip.bytes`, read-only, through libzip (which never copies or writes them).
Archive Open(const ByteView& zip) {
  if (zip.bytes.empty()) throw FileErrorAtByte(zip.name, 0, "empty file, expected a zip archive");
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(zip.bytes.data(), zip.bytes.size(), 0, &error);
  if (source == nullptr) throw FileError(zip.name, "libzip: " + Message(&error));
  zip_t* archive = zip_open_from_source(source, ZIP_RDONLY, &error);
  if (archive == nullptr) {
    zip_source_free(source);
    const bool no_zip = zip_error_code_zip(&error) == ZIP_ER_NOZIP;
    const std::string message = Message(&error);
    throw FileError(zip.name, no_zip ? "no zip end-of-central-directory record: not a zip "
                                       "archive, or cut off (libzip: " +
                                           message + ")"
                                     : "not a readable zip archive (libzip: " + message + ")");
  }
  return Archive(archive);
}

ZipEntry Entry(zip_t* archive, std::uint64_t index, const std::string& zip_name) {
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_stat_index(archive, index, 0, &stat) != 0) {
    throw FileError(zip_name, "entry " + std::to_string(index) +
                                  " of the central directory: libzip: " + zip_strerror(archive));
  }
  ZipEntry entry;
  entry.index = index;
  if ((stat.valid & ZIP_STAT_NAME) != 0) entry.name = stat.name;
  if ((stat.valid & ZIP_STAT_COMP_METHOD) != 0) entry.method = stat.comp_method;
  if ((stat.valid & ZIP_STAT_ENCRYPTION_METHOD) != 0) {
    entry.encrypted = stat.encryption_method != ZIP_EM_NONE;
  }
  if ((stat.valid & ZIP_STAT_CRC) != 0) entry.crc32 = stat.crc;
  if ((stat.valid & ZIP_STAT_COMP_SIZE) != 0) entry.compressed_size = stat.comp_size;
  if ((stat.valid & ZIP_STAT_SIZE) != 0) entry.size = stat.size;
  return entry;
}

std::vector<ZipEntry> List(zip_t* archive, const std::string& zip_name) {
  const zip_int64_t count = zip_get_num_entries(archive, 0);
  std::vector<ZipEntry> entries;
  for (zip_int64_t i = 0; i < count; ++i) {
    entries.push_back(Entry(archive, static_cast<std::uint64_t>(i), zip_name));
  }
  return entries;
}

// What nav refuses before libzip reads a byte: encryption, a method libzip cannot decompress, and
// a size no deflate stream can reach (the output then grows with what inflates, not to the claim).
void CheckReadable(const ZipEntry& entry, const std::string& zip_name) {
  const std::string member = "member " + entry.name;
  if (entry.encrypted) throw FileError(zip_name, member + " is encrypted");
  if (zip_compression_method_supported(entry.method, 0) == 0) {
    throw FileError(zip_name, member + " uses compression method " + std::to_string(entry.method) +
                                  ", which libzip cannot read");
  }
  if (entry.method != ZIP_CM_STORE &&
      entry.size > entry.compressed_size * kMaxDeflateRatio + 1024) {
    throw FileError(zip_name, member + " claims " + std::to_string(entry.size) + " bytes from " +
                                  std::to_string(entry.compressed_size) +
                                  " compressed: more than deflate can expand");
  }
}

std::unique_ptr<FileBytes> Read(zip_t* archive, const ZipEntry& entry,
                                const std::string& zip_name) {
  CheckReadable(entry, zip_name);
  const std::string member = "member " + entry.name;
  MemberFile file(zip_fopen_index(archive, entry.index, 0));
  if (file == nullptr) {
    throw FileError(zip_name, member + ": libzip: " + zip_strerror(archive));
  }
  std::string contents;
  for (;;) {
    const std::size_t at = contents.size();
    contents.resize(at + kReadChunk);
    const zip_int64_t got = zip_fread(file.get(), contents.data() + at, kReadChunk);
    if (got < 0) {
      const bool crc = zip_error_code_zip(zip_file_get_error(file.get())) == ZIP_ER_CRC;
      throw FileError(zip_name, member + (crc ? " fails its CRC-32 check" : "") +
                                    " (libzip: " + zip_file_strerror(file.get()) + ")");
    }
    contents.resize(at + static_cast<std::size_t>(got));
    if (got == 0) break;
  }
  if (contents.size() != entry.size) {
    throw FileError(zip_name, member + " inflates to " + std::to_string(contents.size()) +
                                  " bytes, fewer than the " + std::to_string(entry.size) +
                                  " its header says");
  }
  return std::make_unique<FileBytes>(zip_name + ":" + entry.name, std::move(contents));
}

}  // namespace

bool LooksLikeZip(std::string_view bytes) {
  return bytes.substr(0, 4) == std::string_view("PK\x03\x04", 4) ||
         bytes.substr(0, 4) == std::string_view("PK\x05\x06", 4);
}

std::vector<ZipEntry> ListZipEntries(const ByteView& zip) {
  return List(Open(zip).get(), zip.name);
}

std::unique_ptr<FileBytes> ReadZipEntry(const ByteView& zip, const ZipEntry& entry) {
  return Read(Open(zip).get(), entry, zip.name);
}

std::vector<std::unique_ptr<FileBytes>> ReadZipMembers(const ByteView& zip) {
  const Archive archive = Open(zip);
  std::vector<std::unique_ptr<FileBytes>> members;
  for (const ZipEntry& entry : List(archive.get(), zip.name)) {
    if (!entry.is_directory()) members.push_back(Read(archive.get(), entry, zip.name));
  }
  return members;
}

}  // namespace nav
