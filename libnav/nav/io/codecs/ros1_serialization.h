// ROS1 serialisation of any message type, to and from MessageTable rows.
//
//   Ros1Decoder decoder(registry, "lab4_driver/Vectornav", table);  // compile once
//   decoder.Decode(message_bytes, table, &error);                     // per message: one row
//   Ros1Encoder encoder(registry, "lab4_driver/Vectornav", table);
//   encoder.Encode(table, row, &bytes);
//
// Wire format (little-endian, no padding): numbers as their width; bool/int8/uint8 one byte;
// string = uint32 length + bytes; time = uint32 secs + uint32 nsecs; duration = int32 + int32;
// T[N] = N elements; T[] = uint32 count + elements; nested messages inline.
// Columns follow message_table.h: dotted field paths; time as <name>.secs / <name>.nsecs; fixed
// arrays per element <name>[i] (messages: <name>[i].<field>); variable arrays as <name>.size only
// (their elements are checked against the bytes but not kept). The type is compiled once into a
// flat list of steps. Every length is checked against the bytes left before anything is read or
// allocated. Encoding reads the same columns; an absent column encodes zero / empty, a variable
// array encodes <name>.size zero elements.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "nav/io/codecs/message_definition.h"
#include "nav/io/message_table.h"

namespace nav {

struct Ros1Step;  // one compiled operation (ros1_serialization.cc)

// Decodes messages of one type into rows of one table.
class Ros1Decoder {
 public:
  // Compiles `type` (which must be complete in `registry`) and creates its columns in `table`.
  // Throws nav::Error when the type is incomplete or a column of the same name has another kind.
  Ros1Decoder(const MessageRegistry& registry, std::string_view type, MessageTable& table);
  ~Ros1Decoder();
  Ros1Decoder(Ros1Decoder&&) noexcept;
  Ros1Decoder& operator=(Ros1Decoder&&) noexcept;

  // Appends one row to `table` (the table given to the constructor; columns it does not know get
  // NaN / ""). The caller appends the row's record time. On malformed bytes returns false, leaves
  // the table as it was and says why in `error` (field, byte offset, sizes).
  bool Decode(std::string_view bytes, MessageTable& table, std::string* error) const;

  std::size_t column_count() const { return column_count_; }
  // The smallest serialised size of the type [bytes].
  std::size_t min_size() const { return min_size_; }

 private:
  std::vector<Ros1Step> steps_;
  std::vector<std::vector<Ros1Step>> element_programs_;  // per variable array: how to skip one
  std::vector<std::string> step_names_;                  // field path per step, for errors
  std::size_t column_count_ = 0;
  std::size_t min_size_ = 0;
};

// Serialises rows of a table as messages of one type.
class Ros1Encoder {
 public:
  Ros1Encoder(const MessageRegistry& registry, std::string_view type, const MessageTable& table);
  ~Ros1Encoder();
  Ros1Encoder(Ros1Encoder&&) noexcept;
  Ros1Encoder& operator=(Ros1Encoder&&) noexcept;

  // Appends the serialised message of `row` to `out`.
  void Encode(const MessageTable& table, std::size_t row, std::string* out) const;

 private:
  std::vector<Ros1Step> steps_;
};

}  // namespace nav
