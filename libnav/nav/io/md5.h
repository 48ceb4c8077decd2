// MD5 (RFC 1321), for the md5sum ROS1 connection headers carry. Not for security.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace nav {

std::array<std::uint8_t, 16> Md5(std::string_view data);
// Lower-case hexadecimal digest, 32 characters.
std::string Md5Hex(std::string_view data);

}  // namespace nav
