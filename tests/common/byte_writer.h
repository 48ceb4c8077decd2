// Byte-level builders for tests that hand-craft or damage binary files.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "nav/io/ros2/mcap.h"

namespace nav::testing {

// `v` as `bytes` little-endian bytes.
inline std::string Le(std::uint64_t v, int bytes) {
  std::string s;
  for (int i = 0; i < bytes; ++i) s += static_cast<char>((v >> (8 * i)) & 0xFF);
  return s;
}

// An MCAP file of raw records: magic, a Header record (empty profile and library), the given
// (opcode, content) records, a Footer of zeros, magic.
inline std::string RawMcap(const std::vector<std::pair<std::uint8_t, std::string>>& records) {
  std::string out(kMcapMagic, kMcapMagicSize);
  auto record = [&](std::uint8_t opcode, const std::string& content) {
    out += static_cast<char>(opcode);
    out += Le(content.size(), 8);
    out += content;
  };
  record(0x01, std::string(8, '\0'));
  for (const auto& [opcode, content] : records) record(opcode, content);
  record(0x02, std::string(20, '\0'));
  return out + std::string(kMcapMagic, kMcapMagicSize);
}

// `size` pseudo-random bytes (fixed seed): incompressible data.
inline std::string RandomBytes(std::size_t size) {
  std::mt19937 generator(7);
  std::string bytes(size, '\0');
  for (char& c : bytes) c = static_cast<char>(generator() & 0xFF);
  return bytes;
}

// A zstd frame whose header declares `content_size` bytes (8-byte field, 1 MiB window) but that
// holds one raw block of `raw_bytes` (at most 128 KiB) random bytes: it decompresses to
// raw_bytes and then fails the content-size check.
inline std::string ZstdFrameClaiming(std::uint64_t content_size, std::size_t raw_bytes) {
  // Magic; frame header descriptor 0xC0: 8-byte content size, not single-segment, no checksum,
  // no dictionary; window descriptor 0x50: 2^(10 + 10) bytes.
  std::string frame = Le(0xFD2FB528u, 4) + "\xC0\x50" + Le(content_size, 8);
  // Block header: size << 3 | type (0: raw) << 1 | last block.
  frame += Le((std::uint64_t{raw_bytes} << 3) | 1, 3) + RandomBytes(raw_bytes);
  return frame;
}

}  // namespace nav::testing
