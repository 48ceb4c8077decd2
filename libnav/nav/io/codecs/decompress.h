// Decompressors of the log formats: bz2 and LZ4 frames (ROS1 bag chunks), zstd and LZ4 frames
// (MCAP chunks), zstd (rosbag2 messages), raw deflate (zip members). Each decompresses `in` into
// `out`, expecting at most `size` bytes (the size the file declares). `out` grows with the output
// actually produced (from min(size, 8 * input + 64 KiB), doubling), never to the declared size up
// front, so a damaged or hostile size field cannot make a reader allocate what the data does not
// hold.
//
// Returns true when the stream ends within `size` bytes; `out` then holds the output (possibly
// fewer than `size` bytes: callers that need the exact size compare). Returns false with `error`
// when the data is corrupt, ends early (cut off) or would exceed `size`; `out` then holds what
// was recovered before the problem.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace nav {

bool DecompressBz2(std::string_view in, std::size_t size, std::string* out, std::string* error);
bool DecompressLz4Frame(std::string_view in, std::size_t size, std::string* out,
                        std::string* error);
bool DecompressZstd(std::string_view in, std::size_t size, std::string* out, std::string* error);
// `cut_off`, when given, is set when the data ends before the stream does (a file cut off there):
// `out` then holds only genuine bytes. After damage (zlib reports corrupt data) even the bytes
// already produced may be garbage, since a damaged deflate block can decode before zlib notices.
bool DecompressDeflateRaw(std::string_view in, std::size_t size, std::string* out,
                          std::string* error, bool* cut_off = nullptr);

}  // namespace nav
