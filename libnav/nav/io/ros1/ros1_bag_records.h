// Internal to the ROS1 bag reader and writer: the v2.0 record layout (not a public API).
//
// A bag is the magic line "#ROSBAG V2.0\n" followed by records. A record is
//   uint32 header_len | header | uint32 data_len | data
// and a header is a sequence of fields `uint32 field_len | name '=' value` (value binary).
// Every header has "op" (1 byte): the record kind below.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace nav::ros1_bag {

inline constexpr std::string_view kMagic = "#ROSBAG V2.0\n";

enum Op : std::uint8_t {
  kOpMessageData = 0x02,
  kOpBagHeader = 0x03,
  kOpIndexData = 0x04,
  kOpChunk = 0x05,
  kOpChunkInfo = 0x06,
  kOpConnection = 0x07,
};

// The bag header record's header and data (spaces) add up to this many bytes, so that it can be
// rewritten in place when the bag is closed.
inline constexpr std::size_t kBagHeaderBytes = 4096;

struct Field {
  std::string_view name;
  std::string_view value;
};

// Splits a record header (or a connection record's data) into fields. Returns false when a
// field length runs past the end or a field has no '='.
bool ParseFields(std::string_view header, std::vector<Field>* fields);

const Field* FindField(const std::vector<Field>& fields, std::string_view name);

template <typename T>
bool FieldValue(const std::vector<Field>& fields, std::string_view name, T* value) {
  const Field* field = FindField(fields, name);
  if (field == nullptr || field->value.size() != sizeof(T)) return false;
  std::memcpy(value, field->value.data(), sizeof(T));
  return true;
}

// A ROS1 time field: uint32 secs, uint32 nsecs, to ns since the epoch.
bool TimeFieldValue(const std::vector<Field>& fields, std::string_view name, std::int64_t* time_ns);

struct Record {
  std::uint64_t offset = 0;  // of the header_len field
  std::string_view header;
  std::string_view data;
  std::uint64_t end = 0;  // offset just past the record
  std::uint8_t op = 0;
  std::vector<Field> fields;
};

enum class RecordStatus {
  kOk,
  kEnd,        // no bytes left
  kTruncated,  // the lengths run past the end of the bytes (header parsed if data_truncated)
  kBadHeader,  // malformed header fields or no op
};

// Reads the record at `offset` of `bytes`. On kTruncated with a readable header, `record`
// holds the header and `data` the bytes that are there, and *data_truncated is set.
RecordStatus ReadRecord(std::string_view bytes, std::uint64_t offset, Record* record,
                        bool* data_truncated, std::string* error);

// ReadRecord's results as one value, for the reader's record walks.
struct RecordRead {
  RecordStatus status = RecordStatus::kEnd;
  Record record;
  bool data_truncated = false;
  std::string error;
  // The header was read: the whole record, or its data cut off by the end of the bytes.
  bool usable() const { return status == RecordStatus::kOk || data_truncated; }
};
RecordRead ReadRecordAt(std::string_view bytes, std::uint64_t offset);
// The same into `read`, reusing its field list's storage (no allocation per record in a walk).
void ReadRecordInto(std::string_view bytes, std::uint64_t offset, RecordRead* read);

// Appends a header field / a whole record (writer side).
void AppendField(std::string* header, std::string_view name, std::string_view value);
template <typename T, typename = std::enable_if_t<std::is_arithmetic_v<T>>>
void AppendField(std::string* header, std::string_view name, T value) {
  AppendField(header, name, std::string_view(reinterpret_cast<const char*>(&value), sizeof(T)));
}
void AppendTimeField(std::string* header, std::string_view name, std::int64_t time_ns);
void AppendRecord(std::string* out, std::string_view header, std::string_view data);

}  // namespace nav::ros1_bag
