#include "nav/io/zip_archive.h"

#include <algorithm>
#include <cstring>

#include "nav/core/error.h"
#include "nav/io/checksums.h"
#include "nav/io/decompress.h"

namespace nav {
namespace {

constexpr std::uint32_t kLocalHeaderSignature = 0x04034b50;
constexpr std::uint32_t kCentralHeaderSignature = 0x02014b50;
constexpr std::uint32_t kEndSignature = 0x06054b50;
constexpr std::uint32_t kZip64EndSignature = 0x06064b50;
constexpr std::uint32_t kZip64LocatorSignature = 0x07064b50;
constexpr std::size_t kEndSize = 22;
constexpr std::size_t kCentralHeaderSize = 46;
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

class ZipReader {
 public:
  explicit ZipReader(const ByteView& zip) : zip_(zip), bytes_(zip.bytes) {}

  std::vector<ZipEntry> List() const {
    std::uint64_t end = FindEnd();
    std::uint64_t entries = Get<std::uint16_t>(bytes_, end + 10);
    std::uint64_t directory_size = Get<std::uint32_t>(bytes_, end + 12);
    std::uint64_t directory_offset = Get<std::uint32_t>(bytes_, end + 16);
    if (Get<std::uint16_t>(bytes_, end + 4) != 0 || Get<std::uint16_t>(bytes_, end + 6) != 0) {
      Fail(end, "archives split over several disks are not supported");
    }
    if (end >= 20 && Get<std::uint32_t>(bytes_, end - 20) == kZip64LocatorSignature) {
      const std::uint64_t zip64_end = Get<std::uint64_t>(bytes_, end - 20 + 8);
      if (zip64_end > bytes_.size() || bytes_.size() - zip64_end < 56 ||
          Get<std::uint32_t>(bytes_, zip64_end) != kZip64EndSignature) {
        Fail(end - 20, "zip64 locator points to no zip64 end record");
      }
      entries = Get<std::uint64_t>(bytes_, zip64_end + 32);
      directory_size = Get<std::uint64_t>(bytes_, zip64_end + 40);
      directory_offset = Get<std::uint64_t>(bytes_, zip64_end + 48);
    }
    if (directory_offset > bytes_.size() || directory_size > bytes_.size() - directory_offset) {
      Fail(end, "central directory (offset " + std::to_string(directory_offset) + ", " +
                    std::to_string(directory_size) + " bytes) lies outside the file");
    }
    if (entries > directory_size / kCentralHeaderSize) {
      Fail(end, std::to_string(entries) + " entries cannot fit a " +
                    std::to_string(directory_size) + "-byte central directory");
    }
    std::vector<ZipEntry> result;
    std::uint64_t offset = directory_offset;
    const std::uint64_t directory_end = directory_offset + directory_size;
    for (std::uint64_t i = 0; i < entries; ++i) {
      result.push_back(ReadCentralHeader(offset, directory_end));
    }
    return result;
  }

  std::unique_ptr<FileBytes> Read(const ZipEntry& entry) const {
    const std::uint64_t at = entry.local_header_offset;
    if (at > bytes_.size() || bytes_.size() - at < kLocalHeaderSize ||
        Get<std::uint32_t>(bytes_, at) != kLocalHeaderSignature) {
      Fail(at, "member " + entry.name + ": no local file header here");
    }
    if ((entry.flags & 1) != 0) Fail(at, "member " + entry.name + " is encrypted");
    const std::uint64_t data_at = LocalDataOffset(bytes_, at);
    if (data_at > bytes_.size() || entry.compressed_size > bytes_.size() - data_at) {
      Fail(at, "member " + entry.name + ": its " + std::to_string(entry.compressed_size) +
                   " compressed bytes run past the end of the archive");
    }
    const std::string_view data = bytes_.substr(data_at, entry.compressed_size);
    std::string contents;
    if (entry.method == 0) {
      if (entry.size != entry.compressed_size) {
        Fail(at, "stored member " + entry.name + " has different sizes in its header");
      }
      contents.assign(data);
    } else if (entry.method == 8) {
      contents = Inflate(entry, data, data_at);
    } else {
      Fail(at, "member " + entry.name + " uses compression method " + std::to_string(entry.method) +
                   " (nav reads stored and deflate)");
    }
    if (Crc32(contents) != entry.crc32)
      Fail(data_at, "member " + entry.name + " fails its CRC-32 check");
    return std::make_unique<FileBytes>(zip_.name + ":" + entry.name, std::move(contents));
  }

 private:
  [[noreturn]] void Fail(std::uint64_t offset, const std::string& what) const {
    throw FileErrorAtByte(zip_.name, offset, what);
  }

  std::uint64_t FindEnd() const {
    if (bytes_.empty()) Fail(0, "empty file, expected a zip archive");
    if (bytes_.size() < kEndSize) Fail(0, "too short for a zip archive (no end record)");
    const std::uint64_t last = bytes_.size() - kEndSize;
    const std::uint64_t first = last > 65535 ? last - 65535 : 0;
    for (std::uint64_t at = last + 1; at-- > first;) {
      if (Get<std::uint32_t>(bytes_, at) == kEndSignature &&
          at + kEndSize + Get<std::uint16_t>(bytes_, at + 20) == bytes_.size()) {
        return at;
      }
    }
    Fail(last, "no zip end-of-central-directory record: not a zip archive, or cut off");
  }

  ZipEntry ReadCentralHeader(std::uint64_t& offset, std::uint64_t directory_end) const {
    if (directory_end - offset < kCentralHeaderSize ||
        Get<std::uint32_t>(bytes_, offset) != kCentralHeaderSignature) {
      Fail(offset, "expected a central directory header");
    }
    ZipEntry entry;
    entry.flags = Get<std::uint16_t>(bytes_, offset + 8);
    entry.method = Get<std::uint16_t>(bytes_, offset + 10);
    entry.crc32 = Get<std::uint32_t>(bytes_, offset + 16);
    entry.compressed_size = Get<std::uint32_t>(bytes_, offset + 20);
    entry.size = Get<std::uint32_t>(bytes_, offset + 24);
    const std::uint16_t name_length = Get<std::uint16_t>(bytes_, offset + 28);
    const std::uint16_t extra_length = Get<std::uint16_t>(bytes_, offset + 30);
    const std::uint16_t comment_length = Get<std::uint16_t>(bytes_, offset + 32);
    entry.local_header_offset = Get<std::uint32_t>(bytes_, offset + 42);
    const std::uint64_t total =
        kCentralHeaderSize + std::uint64_t{name_length} + extra_length + comment_length;
    if (directory_end - offset < total) Fail(offset, "central directory header cut off");
    entry.name.assign(bytes_.substr(offset + kCentralHeaderSize, name_length));
    ReadZip64Extra(bytes_.substr(offset + kCentralHeaderSize + name_length, extra_length), &entry,
                   offset);
    offset += total;
    return entry;
  }

  // Zip64 extended information (id 1): 8-byte values for the fields saturated at 0xffffffff,
  // in the order size, compressed size, local header offset.
  void ReadZip64Extra(std::string_view extra, ZipEntry* entry, std::uint64_t offset) const {
    std::size_t at = 0;
    while (extra.size() - at >= 4) {
      const std::uint16_t id = Get<std::uint16_t>(extra, at);
      const std::uint16_t length = Get<std::uint16_t>(extra, at + 2);
      if (extra.size() - at - 4 < length) break;
      if (id == 1) {
        std::size_t field = at + 4;
        const std::size_t field_end = at + 4 + length;
        for (std::uint64_t* value :
             {&entry->size, &entry->compressed_size, &entry->local_header_offset}) {
          if (*value != 0xffffffffu) continue;
          if (field_end - field < 8) Fail(offset, "member " + entry->name + ": bad zip64 field");
          *value = Get<std::uint64_t>(extra, field);
          field += 8;
        }
      }
      at += 4 + length;
    }
  }

  std::string Inflate(const ZipEntry& entry, std::string_view data, std::uint64_t data_at) const {
    if (entry.size > entry.compressed_size * kMaxDeflateRatio + 1024) {
      Fail(data_at, "member " + entry.name + " claims " + std::to_string(entry.size) +
                        " bytes from " + std::to_string(entry.compressed_size) +
                        " compressed: more than deflate can expand");
    }
    // The output grows with what inflates (DecompressDeflateRaw), not to the claimed size.
    std::string out;
    std::string error;
    if (!DecompressDeflateRaw(data, static_cast<std::size_t>(entry.size), &out, &error)) {
      Fail(data_at, "member " + entry.name + ": " + error + " (of " + std::to_string(entry.size) +
                        " claimed)");
    }
    if (out.size() != entry.size) {
      Fail(data_at, "member " + entry.name + " inflates to " + std::to_string(out.size()) +
                        " bytes, fewer than the " + std::to_string(entry.size) +
                        " its header says");
    }
    return out;
  }

  const ByteView& zip_;
  std::string_view bytes_;
};

}  // namespace

bool LooksLikeZip(std::string_view bytes) {
  return bytes.substr(0, 4) == std::string_view("PK\x03\x04", 4) ||
         bytes.substr(0, 4) == std::string_view("PK\x05\x06", 4);
}

std::vector<ZipEntry> ListZipEntries(const ByteView& zip) { return ZipReader(zip).List(); }

std::unique_ptr<FileBytes> ReadZipEntry(const ByteView& zip, const ZipEntry& entry) {
  return ZipReader(zip).Read(entry);
}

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

std::vector<std::unique_ptr<FileBytes>> ReadZipMembers(const ByteView& zip) {
  const ZipReader reader(zip);
  std::vector<std::unique_ptr<FileBytes>> members;
  for (const ZipEntry& entry : reader.List()) {
    if (!entry.is_directory()) members.push_back(reader.Read(entry));
  }
  return members;
}

}  // namespace nav
