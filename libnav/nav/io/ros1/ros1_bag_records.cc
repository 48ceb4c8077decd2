#include "nav/io/ros1/ros1_bag_records.h"

#include "nav/core/time.h"

namespace nav::ros1_bag {

bool ParseFields(std::string_view header, std::vector<Field>* fields) {
  fields->clear();
  std::size_t position = 0;
  while (position < header.size()) {
    if (header.size() - position < 4) return false;
    std::uint32_t length = 0;
    std::memcpy(&length, header.data() + position, 4);
    position += 4;
    if (length > header.size() - position) return false;
    const std::string_view field = header.substr(position, length);
    const std::size_t equals = field.find('=');
    if (equals == std::string_view::npos) return false;
    fields->push_back({field.substr(0, equals), field.substr(equals + 1)});
    position += length;
  }
  return true;
}

const Field* FindField(const std::vector<Field>& fields, std::string_view name) {
  for (const Field& field : fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

bool TimeFieldValue(const std::vector<Field>& fields, std::string_view name,
                    std::int64_t* time_ns) {
  const Field* field = FindField(fields, name);
  if (field == nullptr || field->value.size() != 8) return false;
  std::uint32_t secs = 0;
  std::uint32_t nsecs = 0;
  std::memcpy(&secs, field->value.data(), 4);
  std::memcpy(&nsecs, field->value.data() + 4, 4);
  *time_ns = StampToNanos(secs, nsecs);
  return true;
}

RecordStatus ReadRecord(std::string_view bytes, std::uint64_t offset, Record* record,
                        bool* data_truncated, std::string* error) {
  *data_truncated = false;
  record->offset = offset;
  record->op = 0;
  record->header = std::string_view();
  record->data = std::string_view();
  record->end = 0;
  if (offset >= bytes.size()) return RecordStatus::kEnd;
  const std::uint64_t left = bytes.size() - offset;
  if (left < 4) {
    *error = "record length field cut off (" + std::to_string(left) + " bytes left)";
    return RecordStatus::kTruncated;
  }
  std::uint32_t header_length = 0;
  std::memcpy(&header_length, bytes.data() + offset, 4);
  if (header_length > left - 4) {
    *error = "record header claims " + std::to_string(header_length) + " bytes but only " +
             std::to_string(left - 4) + " remain";
    return RecordStatus::kTruncated;
  }
  record->header = bytes.substr(offset + 4, header_length);
  if (!ParseFields(record->header, &record->fields)) {
    *error = "malformed record header (field lengths do not add up)";
    return RecordStatus::kBadHeader;
  }
  const Field* op = FindField(record->fields, "op");
  if (op == nullptr || op->value.size() != 1) {
    *error = "record header has no 1-byte 'op' field";
    return RecordStatus::kBadHeader;
  }
  record->op = static_cast<std::uint8_t>(op->value[0]);
  const std::uint64_t data_length_at = offset + 4 + header_length;
  if (bytes.size() - data_length_at < 4) {
    *error = "record data length cut off";
    *data_truncated = true;
    record->data = std::string_view();
    record->end = bytes.size();
    return RecordStatus::kTruncated;
  }
  std::uint32_t data_length = 0;
  std::memcpy(&data_length, bytes.data() + data_length_at, 4);
  const std::uint64_t data_at = data_length_at + 4;
  if (data_length > bytes.size() - data_at) {
    *error = "record data claims " + std::to_string(data_length) + " bytes but only " +
             std::to_string(bytes.size() - data_at) + " remain";
    *data_truncated = true;
    record->data = bytes.substr(data_at);
    record->end = bytes.size();
    return RecordStatus::kTruncated;
  }
  record->data = bytes.substr(data_at, data_length);
  record->end = data_at + data_length;
  return RecordStatus::kOk;
}

RecordRead ReadRecordAt(std::string_view bytes, std::uint64_t offset) {
  RecordRead read;
  read.status = ReadRecord(bytes, offset, &read.record, &read.data_truncated, &read.error);
  return read;
}

void ReadRecordInto(std::string_view bytes, std::uint64_t offset, RecordRead* read) {
  read->error.clear();
  read->status = ReadRecord(bytes, offset, &read->record, &read->data_truncated, &read->error);
}

void AppendField(std::string* header, std::string_view name, std::string_view value) {
  const std::uint32_t length = static_cast<std::uint32_t>(name.size() + 1 + value.size());
  header->append(reinterpret_cast<const char*>(&length), 4);
  header->append(name);
  header->push_back('=');
  header->append(value);
}

void AppendTimeField(std::string* header, std::string_view name, std::int64_t time_ns) {
  const std::uint32_t secs = static_cast<std::uint32_t>(time_ns / kNanosPerSecond);
  const std::uint32_t nsecs = static_cast<std::uint32_t>(time_ns % kNanosPerSecond);
  char value[8];
  std::memcpy(value, &secs, 4);
  std::memcpy(value + 4, &nsecs, 4);
  AppendField(header, name, std::string_view(value, 8));
}

void AppendRecord(std::string* out, std::string_view header, std::string_view data) {
  const std::uint32_t header_length = static_cast<std::uint32_t>(header.size());
  const std::uint32_t data_length = static_cast<std::uint32_t>(data.size());
  out->append(reinterpret_cast<const char*>(&header_length), 4);
  out->append(header);
  out->append(reinterpret_cast<const char*>(&data_length), 4);
  out->append(data);
}

}  // namespace nav::ros1_bag
