// RecoverZipMembers: the scan of local file headers that reads what a cut-off or damaged archive
// still holds (libzip refuses an archive without its central directory).
#include <algorithm>
#include <cstring>

#include "nav/io/archives/zip_archive.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/decompress.h"

namespace nav {
namespace {

constexpr std::uint32_t kLocalHeaderSignature = 0x04034b50;
constexpr std::size_t kLocalHeaderSize = 30;
// Deflate cannot expand data by more than about 1032:1.
constexpr std::uint64_t kMaxDeflateRatio = 1032;

template <typename T>
T Get(std::string_view bytes, std::uint64_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

// Where a member's data starts: after its local header, file name and extra field.
std::uint64_t LocalDataOffset(std::string_view bytes, std::uint64_t header_at) {
  return header_at + kLocalHeaderSize + Get<std::uint16_t>(bytes, header_at + 26) +
         Get<std::uint16_t>(bytes, header_at + 28);
}

}  // namespace

std::vector<RecoveredZipMember> RecoverZipMembers(const ByteView& zip) {
  const std::string_view bytes = zip.bytes;
  std::vector<RecoveredZipMember> members;
  std::uint64_t at = 0;
  while (bytes.size() >= kLocalHeaderSize && at <= bytes.size() - kLocalHeaderSize &&
         Get<std::uint32_t>(bytes, at) == kLocalHeaderSignature) {
    const std::uint16_t flags = Get<std::uint16_t>(bytes, at + 6);
    const std::uint16_t method = Get<std::uint16_t>(bytes, at + 8);
    const std::uint32_t crc = Get<std::uint32_t>(bytes, at + 14);
    const std::uint64_t compressed = Get<std::uint32_t>(bytes, at + 18);
    const std::uint64_t size = Get<std::uint32_t>(bytes, at + 22);
    const std::uint64_t name_at = at + kLocalHeaderSize;
    const std::uint64_t data_at = LocalDataOffset(bytes, at);
    if (data_at > bytes.size() || (flags & 1) != 0 || (method != 0 && method != 8)) break;
    // Sizes in a data descriptor after the data (flag 3) or in a zip64 extra: unknown here.
    const bool sizes_known = (flags & 8) == 0 && compressed != 0xffffffffu && size != 0xffffffffu;
    const std::uint64_t available = bytes.size() - data_at;
    const std::string_view data =
        bytes.substr(data_at, sizes_known ? std::min(compressed, available) : available);
    std::string contents, error;
    bool complete = sizes_known && compressed <= available;
    if (method == 0) {
      contents.assign(data.substr(0, sizes_known ? data.size() : 0));
      complete = complete && size == compressed;
    } else {
      const std::uint64_t limit = sizes_known ? size : available * kMaxDeflateRatio + 1024;
      bool cut_off = false;
      complete = DecompressDeflateRaw(data, static_cast<std::size_t>(limit), &contents, &error,
                                      &cut_off) &&
                 complete && contents.size() == size;
      // Damaged deflate data may have decoded to garbage before zlib noticed: only the prefix of
      // a member whose data the file's end cuts (the archive cut off) is genuine. Data that is all
      // there yet ends early is damaged too.
      const bool genuine_cut = cut_off && (!sizes_known || compressed > available);
      if (!complete && !genuine_cut && !contents.empty()) {
        error += ": the member's data is damaged, not used";
        contents.clear();
      }
    }
    if (complete && Crc32(contents) != crc) {
      // Damage that inflated without an error: where it starts is unknown, so nothing is kept.
      complete = false;
      error = "CRC-32 mismatch: the member's data is damaged somewhere, not used";
      contents.clear();
    }
    const std::string name(bytes.substr(
        name_at,
        std::min<std::uint64_t>(Get<std::uint16_t>(bytes, at + 26), bytes.size() - name_at)));
    std::string damage;
    if (!complete) {
      damage = std::to_string(contents.size()) + " of " +
               (sizes_known ? std::to_string(size) : std::string("an unknown number of")) +
               " bytes recovered (" +
               (error.empty() ? std::string("the archive ends inside the member") : error) + ")";
    }
    members.push_back(
        {std::make_unique<FileBytes>(zip.name + ":" + name, std::move(contents)), damage});
    if (!complete) break;
    at = data_at + compressed;
  }
  return members;
}

}  // namespace nav
