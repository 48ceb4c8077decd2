#include "common/zip_writer.h"

#include <zlib.h>

#include <gtest/gtest.h>

namespace nav::testing {
namespace {

template <typename T>
void Put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

std::string RawDeflate(const std::string& data) {
  z_stream stream{};
  EXPECT_EQ(deflateInit2(&stream, 9, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&stream, data.size()), '\0');
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  stream.avail_in = static_cast<uInt>(data.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  return out;
}

std::string MakeZip(const std::vector<ZipMember>& members) {
  std::string zip;
  std::string directory;
  for (const ZipMember& member : members) {
    const std::string data = member.method == 8 ? RawDeflate(member.contents) : member.contents;
    const std::uint32_t crc =
        static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(member.contents.data()),
                                         static_cast<uInt>(member.contents.size())));
    const std::uint32_t offset = static_cast<std::uint32_t>(zip.size());
    Put<std::uint32_t>(zip, 0x04034b50);
    Put<std::uint16_t>(zip, 20);
    Put<std::uint16_t>(zip, 0);
    Put<std::uint16_t>(zip, member.method);
    Put<std::uint32_t>(zip, 0);  // time, date
    Put<std::uint32_t>(zip, crc);
    Put<std::uint32_t>(zip, static_cast<std::uint32_t>(data.size()));
    Put<std::uint32_t>(zip, static_cast<std::uint32_t>(member.contents.size()));
    Put<std::uint16_t>(zip, static_cast<std::uint16_t>(member.name.size()));
    Put<std::uint16_t>(zip, 0);
    zip += member.name + data;

    std::string extra;
    if (member.zip64) {
      Put<std::uint16_t>(extra, 1);
      Put<std::uint16_t>(extra, 24);
      Put<std::uint64_t>(extra, member.contents.size());
      Put<std::uint64_t>(extra, data.size());
      Put<std::uint64_t>(extra, offset);
    }
    Put<std::uint32_t>(directory, 0x02014b50);
    Put<std::uint16_t>(directory, 45);
    Put<std::uint16_t>(directory, 20);
    Put<std::uint16_t>(directory, 0);
    Put<std::uint16_t>(directory, member.method);
    Put<std::uint32_t>(directory, 0);
    Put<std::uint32_t>(directory, crc);
    Put<std::uint32_t>(directory,
                       member.zip64 ? 0xffffffffu : static_cast<std::uint32_t>(data.size()));
    Put<std::uint32_t>(
        directory, member.zip64 ? 0xffffffffu : static_cast<std::uint32_t>(member.contents.size()));
    Put<std::uint16_t>(directory, static_cast<std::uint16_t>(member.name.size()));
    Put<std::uint16_t>(directory, static_cast<std::uint16_t>(extra.size()));
    Put<std::uint16_t>(directory, 0);  // comment
    Put<std::uint16_t>(directory, 0);  // disk
    Put<std::uint16_t>(directory, 0);  // internal attributes
    Put<std::uint32_t>(directory, 0);  // external attributes
    Put<std::uint32_t>(directory, member.zip64 ? 0xffffffffu : offset);
    directory += member.name + extra;
  }
  const std::uint32_t directory_offset = static_cast<std::uint32_t>(zip.size());
  zip += directory;
  Put<std::uint32_t>(zip, 0x06054b50);
  Put<std::uint16_t>(zip, 0);
  Put<std::uint16_t>(zip, 0);
  Put<std::uint16_t>(zip, static_cast<std::uint16_t>(members.size()));
  Put<std::uint16_t>(zip, static_cast<std::uint16_t>(members.size()));
  Put<std::uint32_t>(zip, static_cast<std::uint32_t>(directory.size()));
  Put<std::uint32_t>(zip, directory_offset);
  Put<std::uint16_t>(zip, 0);
  return zip;
}

std::string Repeated(std::size_t size) {
  std::string text;
  for (std::size_t i = 0; text.size() < size; ++i) text += "line " + std::to_string(i) + "\n";
  text.resize(size);
  return text;
}

}  // namespace nav::testing
