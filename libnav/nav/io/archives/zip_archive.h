// Reading zip archives: students share bags zipped (the real ROS1 sample is donut.zip holding
// donut.bag). libzip reads the archive (central directory, zip64, the methods it decompresses,
// the CRC-32 of every member); members are returned as in-memory FileBytes named "ARCHIVE:MEMBER"
// (e.g. "donut.zip:donut.bag"), so readers report that name. Encrypted members and methods libzip
// cannot decompress are errors naming the member. Errors are nav::Error naming the archive.
// libzip refuses an archive cut off before its central directory: RecoverZipMembers, nav's own
// scan of the local file headers, reads what such an archive still holds.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "nav/io/file_bytes.h"

namespace nav {

// True when `bytes` starts with a zip local file header (or is an empty archive).
bool LooksLikeZip(std::string_view bytes);

struct ZipEntry {
  std::string name;          // path inside the archive, '/' separated
  std::uint64_t index = 0;   // position in the central directory
  std::uint16_t method = 0;  // 0 stored, 8 deflate, ...
  bool encrypted = false;
  std::uint32_t crc32 = 0;
  std::uint64_t compressed_size = 0;
  std::uint64_t size = 0;

  bool is_directory() const { return !name.empty() && name.back() == '/'; }
};

// The entries of the central directory, in archive order.
std::vector<ZipEntry> ListZipEntries(const ByteView& zip);

// The uncompressed bytes of one entry, named "ARCHIVE:MEMBER".
std::unique_ptr<FileBytes> ReadZipEntry(const ByteView& zip, const ZipEntry& entry);

// Every file (not directory) member, in archive order.
std::vector<std::unique_ptr<FileBytes>> ReadZipMembers(const ByteView& zip);

// For an archive that the calls above reject (cut off, so without its central directory; or a
// member whose data is damaged): the members found by their local file headers from the start of
// the file, each with what inflates before the cut (a prefix of the member, which the log readers
// take as a file cut off there). A member whose data is damaged (deflate errors, CRC-32 mismatch)
// is empty: deflate has no check of its own, so bytes decoded before the damage showed may be
// garbage. `damage` says what was lost, "" when the member is intact (sizes and CRC-32 as its
// header says). The scan stops at the first member whose end cannot be known (cut, damaged, or
// sizes in a data descriptor).
struct RecoveredZipMember {
  std::unique_ptr<FileBytes> bytes;
  std::string damage;
};
std::vector<RecoveredZipMember> RecoverZipMembers(const ByteView& zip);

}  // namespace nav
