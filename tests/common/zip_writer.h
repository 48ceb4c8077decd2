// A minimal zip writer for the tests (stored and deflate members, optional zip64 extra fields),
// so that readers can be fed archives whose fields a test then damages.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nav::testing {

struct ZipMember {
  std::string name;
  std::string contents;
  std::uint16_t method = 8;  // 0 stored, 8 deflate
  bool zip64 = false;  // sizes and offset saturated in the central header, given in a zip64 extra
};

// Local headers, data, central directory, end record. Offsets in the result: a member's local
// header at its offset (sizes at +18 compressed, +22 uncompressed); its central header after all
// data (sizes at +20 compressed, +24 uncompressed).
std::string MakeZip(const std::vector<ZipMember>& members);

// Raw deflate (no zlib header) of `data` at level 9.
std::string RawDeflate(const std::string& data);

// `size` bytes of numbered text lines ("line 0\nline 1\n...").
std::string Repeated(std::size_t size);

}  // namespace nav::testing
