#include "nav/io/codecs/decompress.h"

#include <bzlib.h>
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <memory>

namespace nav {
namespace {

std::string TooMuch(const char* codec, std::size_t size) {
  return std::string(codec) + " data decompresses to more than the declared " +
         std::to_string(size) + " bytes";
}

std::string EndsEarly(const char* codec, std::size_t produced) {
  return std::string(codec) + " data ends early (cut off) after " + std::to_string(produced) +
         " bytes";
}

// The output buffer's limit: one byte more than the declared size, so that a stream of exactly
// `size` bytes always finds room to finish (its end mark, checksum) and one longer is caught.
std::size_t Limit(std::size_t size) { return size + (size < SIZE_MAX ? 1 : 0); }

// The first allocation: the limit, but at most 8 times the input plus 64 KiB.
void StartOutput(std::string_view in, std::size_t size, std::string* out) {
  out->resize(std::min<std::size_t>(Limit(size), in.size() * 8 + (1 << 16)));
}

// Grows `out` towards the limit as a decompressor needs room: memory follows real output. False
// when `out` is already at the limit.
bool GrowOutput(std::string* out, std::size_t size) {
  if (out->size() >= Limit(size)) return false;
  out->resize(std::min<std::size_t>(Limit(size), std::max<std::size_t>(out->size() * 2, 1 << 16)));
  return true;
}

// The end of every decompressor: `out` cut to what was produced; a stream longer than `size` is
// an error.
bool Finish(bool ok, const char* codec, std::size_t size, std::size_t produced, std::string* out,
            std::string* error) {
  if (ok && produced > size) {
    ok = false;
    *error = TooMuch(codec, size);
  }
  out->resize(std::min(produced, size));
  return ok;
}

}  // namespace

bool DecompressBz2(std::string_view in, std::size_t size, std::string* out, std::string* error) {
  StartOutput(in, size, out);
  bz_stream stream{};
  if (BZ2_bzDecompressInit(&stream, 0, 0) != BZ_OK) {
    *error = "bz2: cannot initialise the decompressor";
    out->clear();
    return false;
  }
  stream.next_in = const_cast<char*>(in.data());
  stream.avail_in = static_cast<unsigned int>(in.size());
  std::size_t produced = 0;
  bool ok = false;
  while (true) {
    stream.next_out = out->data() + produced;
    stream.avail_out = static_cast<unsigned int>(out->size() - produced);
    const int status = BZ2_bzDecompress(&stream);
    produced = out->size() - stream.avail_out;
    if (status == BZ_STREAM_END) {
      ok = true;
      break;
    }
    if (status != BZ_OK) {
      *error = "bz2 data corrupt (bzlib status " + std::to_string(status) + ") after " +
               std::to_string(produced) + " bytes";
      break;
    }
    if (stream.avail_out == 0) {
      if (!GrowOutput(out, size)) {
        *error = TooMuch("bz2", size);
        break;
      }
    } else if (stream.avail_in == 0) {
      *error = EndsEarly("bz2", produced);
      break;
    }
  }
  BZ2_bzDecompressEnd(&stream);
  return Finish(ok, "bz2", size, produced, out, error);
}

bool DecompressLz4Frame(std::string_view in, std::size_t size, std::string* out,
                        std::string* error) {
  StartOutput(in, size, out);
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    *error = "lz4: cannot initialise the decompressor";
    out->clear();
    return false;
  }
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> context(
      raw, &LZ4F_freeDecompressionContext);
  std::size_t consumed = 0;
  std::size_t produced = 0;
  bool ok = false;
  while (true) {
    std::size_t in_size = in.size() - consumed;
    std::size_t out_size = out->size() - produced;
    const std::size_t hint = LZ4F_decompress(context.get(), out->data() + produced, &out_size,
                                             in.data() + consumed, &in_size, nullptr);
    consumed += in_size;
    produced += out_size;
    if (LZ4F_isError(hint)) {
      *error = std::string("lz4 data corrupt (") + LZ4F_getErrorName(hint) + ") after " +
               std::to_string(produced) + " bytes";
      break;
    }
    if (hint == 0) {  // frame complete
      ok = true;
      break;
    }
    if (produced == out->size()) {
      if (!GrowOutput(out, size)) {
        *error = TooMuch("lz4", size);
        break;
      }
    } else if (consumed == in.size() && out_size == 0) {
      *error = EndsEarly("lz4", produced);
      break;
    }
  }
  return Finish(ok, "lz4", size, produced, out, error);
}

bool DecompressZstd(std::string_view in, std::size_t size, std::string* out, std::string* error) {
  StartOutput(in, size, out);
  const std::unique_ptr<ZSTD_DStream, decltype(&ZSTD_freeDStream)> stream(ZSTD_createDStream(),
                                                                          &ZSTD_freeDStream);
  if (!stream) {
    *error = "zstd: cannot create a decompression stream";
    out->clear();
    return false;
  }
  // Windows up to 2 GiB, as the one-shot ZSTD_decompress accepts (a single-segment frame's window
  // is its whole content; the streaming default stops at 128 MiB).
  ZSTD_DCtx_setParameter(stream.get(), ZSTD_d_windowLogMax, 31);
  ZSTD_inBuffer input{in.data(), in.size(), 0};
  std::size_t produced = 0;
  bool ok = false;
  while (true) {
    ZSTD_outBuffer output{out->data() + produced, out->size() - produced, 0};
    const std::size_t hint = ZSTD_decompressStream(stream.get(), &output, &input);
    produced += output.pos;
    if (ZSTD_isError(hint)) {
      *error = std::string("zstd data corrupt (") + ZSTD_getErrorName(hint) + ") after " +
               std::to_string(produced) + " bytes";
      break;
    }
    if (hint == 0 && input.pos == input.size) {  // last frame complete, input used up
      ok = true;
      break;
    }
    if (produced == out->size()) {
      if (!GrowOutput(out, size)) {
        *error = TooMuch("zstd", size);
        break;
      }
    } else if (input.pos == input.size && output.pos == 0) {
      *error = EndsEarly("zstd", produced);
      break;
    }
  }
  return Finish(ok, "zstd", size, produced, out, error);
}

bool DecompressDeflateRaw(std::string_view in, std::size_t size, std::string* out,
                          std::string* error, bool* cut_off) {
  if (cut_off != nullptr) *cut_off = false;
  StartOutput(in, size, out);
  z_stream stream{};
  if (inflateInit2(&stream, -MAX_WBITS) != Z_OK) {
    *error = "deflate: cannot initialise zlib";
    out->clear();
    return false;
  }
  // zlib counts in uInt: fed and drained in pieces of at most 1 GiB.
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  std::size_t consumed = 0;
  std::size_t produced = 0;
  bool ok = false;
  while (true) {
    const uInt in_piece = static_cast<uInt>(std::min(in.size() - consumed, kPiece));
    const uInt out_piece = static_cast<uInt>(std::min(out->size() - produced, kPiece));
    stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + consumed));
    stream.avail_in = in_piece;
    stream.next_out = reinterpret_cast<Bytef*>(out->data() + produced);
    stream.avail_out = out_piece;
    const int status = inflate(&stream, Z_NO_FLUSH);
    consumed += in_piece - stream.avail_in;
    produced += out_piece - stream.avail_out;
    if (status == Z_STREAM_END) {
      ok = true;
      break;
    }
    if (status != Z_OK && status != Z_BUF_ERROR) {  // Z_BUF_ERROR: no room or no input
      *error = "deflate data corrupt (zlib status " + std::to_string(status) + ") after " +
               std::to_string(produced) + " bytes";
      break;
    }
    if (produced == out->size()) {
      if (!GrowOutput(out, size)) {
        *error = TooMuch("deflate", size);
        break;
      }
    } else if (consumed == in.size()) {
      *error = EndsEarly("deflate", produced);
      if (cut_off != nullptr) *cut_off = true;
      break;
    } else if (stream.avail_in == in_piece && stream.avail_out == out_piece) {
      *error = "deflate data makes no progress after " + std::to_string(produced) + " bytes";
      break;
    }
  }
  inflateEnd(&stream);
  return Finish(ok, "deflate", size, produced, out, error);
}

}  // namespace nav
