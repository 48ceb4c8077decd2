// CRC-32/ISO-HDLC (the zlib / PNG / MCAP CRC): reflected polynomial 0xEDB88320, initial value
// 0xFFFFFFFF, final XOR 0xFFFFFFFF. Check value: Crc32("123456789") == 0xCBF43926.
#pragma once

#include <cstdint>
#include <string_view>

namespace nav {

// CRC of `bytes`. To checksum data in pieces, pass the previous result as `crc`:
// Crc32(b, Crc32(a)) == Crc32(a + b).
std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc = 0);

}  // namespace nav
