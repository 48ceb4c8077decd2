// Checksums the container formats carry, computed by Debian's libraries.
//   Crc32: CRC-32/ISO-HDLC (the zlib / PNG / MCAP / zip CRC), zlib's crc32_z.
//     Check value: Crc32("123456789") == 0xCBF43926.
//   Md5Hex: MD5 (RFC 1321), libmd's, for the md5sum ROS1 connection headers carry. Not for
//     security.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace nav {

// CRC of `bytes`. To checksum data in pieces, pass the previous result as `crc`:
// Crc32(b, Crc32(a)) == Crc32(a + b).
std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc = 0);

// Lower-case hexadecimal MD5 digest of `data`, 32 characters.
std::string Md5Hex(std::string_view data);

}  // namespace nav
