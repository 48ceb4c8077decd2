#include "nav/io/codecs/checksums.h"

#include <md5.h>
#include <zlib.h>

namespace nav {

std::uint32_t Crc32(std::string_view bytes, std::uint32_t crc) {
  return static_cast<std::uint32_t>(
      crc32_z(crc, reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
}

std::string Md5Hex(std::string_view data) {
  char hex[MD5_DIGEST_STRING_LENGTH];
  MD5Data(reinterpret_cast<const std::uint8_t*>(data.data()), data.size(), hex);
  return std::string(hex, MD5_DIGEST_STRING_LENGTH - 1);
}

}  // namespace nav
