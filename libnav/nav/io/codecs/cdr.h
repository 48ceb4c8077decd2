// CDR (ROS2's serialisation: rosbag2, MCAP "cdr") of any message, decoded from and encoded to
// MessageTable rows from its parsed definition (nav/io/codecs/message_definition.h). Wire format: a
// 4-byte encapsulation header (0x00 0x01 = CDR_LE, 0x00 0x00 = CDR_BE; options ignored; PL_CDR
// and XCDR2 rejected), then the fields in order, each primitive aligned to its size (max 8)
// relative to the first byte after the header; strings: uint32 length including the NUL, the
// bytes, the NUL; wstring: uint32 length (no terminator) then one 4-byte code unit per character;
// variable and bounded sequences: uint32 count then the elements (aligned only when there is at
// least one); fixed arrays: the elements only; nested messages inline. An empty message is one
// uint8 (ROS2's structure_needs_at_least_one_member). (ROS1 serialisation is
// nav/io/codecs/ros1_serialization.h.)
// A CdrCodec compiles a type into flat decode steps once per topic; AppendRow then runs them
// per message without lookups. Every length is checked against the bytes left before anything is
// allocated. Output follows MessageTable's column rules (nav/io/message_table.h): nested fields
// joined with '.', fixed arrays one column per element ("[i]"), variable arrays only "<name>.size".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/time.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/message_table.h"

namespace nav {

class CdrCodec {
 public:
  struct ColumnSpec {
    std::string name;
    Column::Kind kind = Column::Kind::kNumber;
  };

  // Compiles the steps of `type` ("pkg/Type" or "pkg/msg/Type"); every type it needs must be in
  // `registry` (throws nav::Error naming the missing type otherwise).
  CdrCodec(const MessageRegistry& registry, std::string_view type);

  const std::string& type() const { return type_; }
  // The table layout a decoded message fills, in order.
  const std::vector<ColumnSpec>& columns() const { return columns_; }

  // Adds the codec's columns (in order) to an empty `table`, so that AppendRow can address them by
  // position.
  void PrepareTable(MessageTable& table) const;
  // Decodes one serialised message and appends a row (and `record_time_ns`) to a prepared table.
  // On malformed bytes returns false, leaves the table unchanged and sets `*error` to what was
  // expected at which byte of the message.
  bool AppendRow(std::string_view bytes, TimeNs record_time_ns, MessageTable& table,
                 std::string* error) const;

  // Encodes rows of a table: binds the codec's columns to `table`'s by name once (missing columns
  // encode as 0 / ""; a variable array encodes "<name>.size" default elements).
  class RowEncoder {
   public:
    // Appends the serialised row (CDR_LE: encapsulation header, little-endian) to `*out`.
    void Encode(std::size_t row, std::string* out) const;

   private:
    friend class CdrCodec;
    RowEncoder(const CdrCodec& codec, std::vector<const Column*> bound)
        : codec_(&codec), bound_(std::move(bound)) {}
    const CdrCodec* codec_;
    std::vector<const Column*> bound_;  // per codec column, nullptr when the table lacks it
  };
  RowEncoder BindForEncoding(const MessageTable& table) const;

  // One decode/encode step (public for the implementation's functions; not an API).
  struct Step {
    enum class Op : std::uint8_t { kNumber, kString, kWString, kSequence };
    Op op = Op::kNumber;
    RosPrimitive primitive = RosPrimitive::kFloat64;  // kNumber, and kSequence of numbers
    std::uint8_t size = 0;                            // bytes of one numeric element
    std::uint32_t count = 1;  // consecutive elements (fixed arrays), one column each
    int column = -1;          // first column, -1 inside sequence elements (nothing kept)
    std::uint32_t bound = 0;  // bounded sequence / string bound, 0 = none
    int element_plan = -1;    // kSequence of strings or messages: plan of one element
    std::uint32_t min_element_bytes = 1;  // lower bound of one element's size (length checks)
  };
  using Plan = std::vector<Step>;

 private:
  void CompilePlan(const MessageRegistry& registry, const MessageSpec& spec,
                   const std::string& prefix, bool keep, int depth, Plan& plan);
  void AddField(const MessageRegistry& registry, const FieldSpec& field, const std::string& name,
                bool keep, int depth, Plan& plan);
  int AddColumn(const std::string& name, Column::Kind kind, bool keep);
  std::uint32_t MinBytes(const Plan& plan) const;
  // Counts compiled fields/steps; throws nav::Error beyond the limit (absurd fixed arrays).
  void CountCompiled(std::size_t steps, const std::string& name);
  std::size_t compiled_fields_ = 0;

  std::string type_;
  std::vector<ColumnSpec> columns_;
  std::vector<Plan> plans_;  // plans_[0]: the message; others: sequence elements
};

}  // namespace nav
