#include "nav/io/codecs/cdr.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "nav/core/error.h"

namespace nav {
namespace {

using Step = CdrCodec::Step;
using Plan = CdrCodec::Plan;

constexpr int kMaxNesting = 64;
// Columns and compiled fields a type may have: a definition (from the file) declaring fixed
// arrays of billions of elements is rejected before it is expanded.
constexpr std::size_t kMaxColumns = 100000;
constexpr std::size_t kMaxCompiledFields = 1000000;
// Cap on the elements a variable array of zero-size elements may claim (nothing to bound it by).
constexpr std::uint32_t kMaxEmptyElements = 1u << 20;
// Cap on default elements written for a "<name>.size" column when encoding.
constexpr std::uint32_t kMaxEncodedElements = 1u << 20;

bool HostIsLittleEndian() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

template <typename T>
T ByteSwap(T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  std::reverse(bytes, bytes + sizeof(T));
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

// Cursor over one message's bytes. Alignment is relative to `origin`, the first byte after the
// encapsulation header.
class Reader {
 public:
  Reader(std::string_view bytes, std::size_t origin, bool swap, std::string* error)
      : bytes_(bytes), pos_(origin), origin_(origin), swap_(swap), error_(error) {}

  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t pos() const { return pos_; }

  bool Fail(const std::string& what) {
    if (error_ != nullptr) *error_ = "at byte " + std::to_string(pos_) + ": " + what;
    return false;
  }

  // Skips padding so that the position is a multiple of `n` from the origin (n = 1, 2, 4, 8).
  bool Align(std::size_t n) {
    if (n <= 1) return true;
    const std::size_t pad = (n - (pos_ - origin_) % n) % n;
    if (pad > remaining()) return Fail("message ends inside alignment padding");
    pos_ += pad;
    return true;
  }

  bool Skip(std::size_t n, const char* what) {
    if (n > remaining()) {
      return Fail(std::string("expected ") + std::to_string(n) + " bytes of " + what + ", " +
                  std::to_string(remaining()) + " left");
    }
    pos_ += n;
    return true;
  }

  template <typename T>
  bool Read(T* value) {
    if (!Align(sizeof(T))) return false;
    if (sizeof(T) > remaining()) {
      return Fail("message ends inside a " + std::to_string(sizeof(T)) + "-byte field");
    }
    std::memcpy(value, bytes_.data() + pos_, sizeof(T));
    if (swap_) *value = ByteSwap(*value);
    pos_ += sizeof(T);
    return true;
  }

  std::string_view Take(std::size_t n) {
    const std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }

 private:
  std::string_view bytes_;
  std::size_t pos_;
  std::size_t origin_;
  bool swap_;
  std::string* error_;
};

// Reads one numeric primitive as double (integers are exact up to 2^53).
bool ReadNumber(Reader& reader, RosPrimitive primitive, double* out) {
  switch (primitive) {
    case RosPrimitive::kBool:
    case RosPrimitive::kUint8: {
      std::uint8_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kInt8: {
      std::int8_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kInt16: {
      std::int16_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kUint16: {
      std::uint16_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kInt32: {
      std::int32_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kUint32: {
      std::uint32_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kInt64: {
      std::int64_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = static_cast<double>(v);
      return true;
    }
    case RosPrimitive::kUint64: {
      std::uint64_t v = 0;
      if (!reader.Read(&v)) return false;
      *out = static_cast<double>(v);
      return true;
    }
    case RosPrimitive::kFloat32: {
      float v = 0;
      if (!reader.Read(&v)) return false;
      *out = v;
      return true;
    }
    case RosPrimitive::kFloat64:
      return reader.Read(out);
    default:
      return reader.Fail("internal: not a numeric primitive");
  }
}

void AppendUtf8(std::uint32_t code, std::string* out) {
  if (code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) code = 0xFFFD;
  if (code < 0x80) {
    *out += static_cast<char>(code);
  } else if (code < 0x800) {
    *out += static_cast<char>(0xC0 | (code >> 6));
    *out += static_cast<char>(0x80 | (code & 0x3F));
  } else if (code < 0x10000) {
    *out += static_cast<char>(0xE0 | (code >> 12));
    *out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    *out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    *out += static_cast<char>(0xF0 | (code >> 18));
    *out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
    *out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    *out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

// Decodes UTF-8 into code points (an invalid byte becomes U+FFFD).
std::vector<std::uint32_t> Utf8CodePoints(std::string_view text) {
  std::vector<std::uint32_t> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t extra = 0;
    std::uint32_t code = c;
    if (c >= 0xF0 && c < 0xF8) {
      extra = 3;
      code = c & 0x07u;
    } else if (c >= 0xE0) {
      extra = 2;
      code = c & 0x0Fu;
    } else if (c >= 0xC0) {
      extra = 1;
      code = c & 0x1Fu;
    } else if (c >= 0x80) {
      extra = 99;  // stray continuation byte
    }
    bool ok = extra != 99 && i + extra < text.size();
    for (std::size_t k = 1; ok && k <= extra; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0u) != 0x80u) ok = false;
      code = (code << 6) | (next & 0x3Fu);
    }
    out.push_back(ok ? code : 0xFFFDu);
    i += ok ? extra + 1 : 1;
  }
  return out;
}

class Decoder {
 public:
  Decoder(const std::vector<Plan>& plans, Column* columns) : plans_(plans), columns_(columns) {}

  bool Run(const Plan& plan, Reader& reader) {
    for (const Step& step : plan) {
      switch (step.op) {
        case Step::Op::kNumber:
          for (std::uint32_t i = 0; i < step.count; ++i) {
            double value = 0;
            if (!ReadNumber(reader, step.primitive, &value)) return false;
            if (step.column >= 0)
              columns_[step.column + static_cast<int>(i)].numbers.push_back(value);
          }
          break;
        case Step::Op::kString:
        case Step::Op::kWString:
          for (std::uint32_t i = 0; i < step.count; ++i) {
            std::string* text = nullptr;
            if (step.column >= 0) {
              auto& texts = columns_[step.column + static_cast<int>(i)].texts;
              texts.emplace_back();
              text = &texts.back();
            }
            const bool ok = step.op == Step::Op::kString ? String(reader, step.bound, text)
                                                         : WString(reader, step.bound, text);
            if (!ok) return false;
          }
          break;
        case Step::Op::kSequence:
          if (!Sequence(step, reader)) return false;
          break;
      }
    }
    return true;
  }

 private:
  bool String(Reader& reader, std::uint32_t bound, std::string* out) {
    std::uint32_t length = 0;
    if (!reader.Read(&length)) return false;
    if (length > reader.remaining()) {
      return reader.Fail("string length " + std::to_string(length) + " exceeds the " +
                         std::to_string(reader.remaining()) + " bytes left");
    }
    std::string_view bytes = reader.Take(length);
    if (!bytes.empty()) {
      if (bytes.back() != '\0') return reader.Fail("CDR string not terminated by NUL");
      bytes.remove_suffix(1);
    }
    if (bound > 0 && bytes.size() > bound) {
      return reader.Fail("string of " + std::to_string(bytes.size()) + " bytes exceeds its bound " +
                         std::to_string(bound));
    }
    if (out != nullptr) out->assign(bytes.data(), bytes.size());
    return true;
  }

  bool WString(Reader& reader, std::uint32_t bound, std::string* out) {
    std::uint32_t length = 0;
    if (!reader.Read(&length)) return false;
    if (length > reader.remaining() / 4) {
      return reader.Fail("wstring length " + std::to_string(length) + " exceeds the bytes left");
    }
    if (bound > 0 && length > bound) return reader.Fail("wstring exceeds its bound");
    for (std::uint32_t i = 0; i < length; ++i) {
      std::uint32_t code = 0;
      if (!reader.Read(&code)) return false;
      if (out != nullptr) AppendUtf8(code, out);
    }
    return true;
  }

  bool Sequence(const Step& step, Reader& reader) {
    std::uint32_t count = 0;
    if (!reader.Read(&count)) return false;
    if (step.bound > 0 && count > step.bound) {
      return reader.Fail("sequence of " + std::to_string(count) + " elements exceeds its bound " +
                         std::to_string(step.bound));
    }
    // Bound the count by the bytes left before touching anything.
    const std::size_t max_count = step.min_element_bytes == 0
                                      ? kMaxEmptyElements
                                      : reader.remaining() / step.min_element_bytes;
    if (count > max_count) {
      return reader.Fail("sequence length " + std::to_string(count) + " exceeds the " +
                         std::to_string(reader.remaining()) + " bytes left");
    }
    if (step.element_plan < 0) {
      if (count > 0) {
        if (!reader.Align(step.size)) return false;
        if (!reader.Skip(static_cast<std::size_t>(count) * step.size, "sequence elements")) {
          return false;
        }
      }
    } else {
      const Plan& element = plans_[static_cast<std::size_t>(step.element_plan)];
      for (std::uint32_t i = 0; i < count; ++i) {
        if (!Run(element, reader)) return false;
      }
    }
    if (step.column >= 0) columns_[step.column].numbers.push_back(count);
    return true;
  }

  const std::vector<Plan>& plans_;
  Column* columns_;
};

class Writer {
 public:
  Writer(std::string* out, std::size_t origin) : out_(out), origin_(origin) {}

  void Align(std::size_t n) {
    if (n <= 1) return;
    const std::size_t pad = (n - (out_->size() - origin_) % n) % n;
    out_->append(pad, '\0');
  }

  template <typename T>
  void Write(T value) {
    Align(sizeof(T));
    if (!HostIsLittleEndian()) value = ByteSwap(value);
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    out_->append(bytes, sizeof(T));
  }

  void Bytes(std::string_view bytes) { out_->append(bytes.data(), bytes.size()); }
  std::size_t size() const { return out_->size() - origin_; }

 private:
  std::string* out_;
  std::size_t origin_;
};

// Converts a table value to an integer type: NaN becomes 0, out-of-range values saturate.
template <typename T>
T ToInteger(double value) {
  if (std::isnan(value)) return 0;
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (value <= lo) return std::numeric_limits<T>::min();
  if (value >= hi) return std::numeric_limits<T>::max();
  return static_cast<T>(std::llround(value));
}

void WriteNumber(Writer& writer, RosPrimitive primitive, double value) {
  switch (primitive) {
    case RosPrimitive::kBool:
      writer.Write<std::uint8_t>(!std::isnan(value) && value != 0 ? 1 : 0);
      break;
    case RosPrimitive::kUint8:
      writer.Write(ToInteger<std::uint8_t>(value));
      break;
    case RosPrimitive::kInt8:
      writer.Write(ToInteger<std::int8_t>(value));
      break;
    case RosPrimitive::kInt16:
      writer.Write(ToInteger<std::int16_t>(value));
      break;
    case RosPrimitive::kUint16:
      writer.Write(ToInteger<std::uint16_t>(value));
      break;
    case RosPrimitive::kInt32:
      writer.Write(ToInteger<std::int32_t>(value));
      break;
    case RosPrimitive::kUint32:
      writer.Write(ToInteger<std::uint32_t>(value));
      break;
    case RosPrimitive::kInt64:
      writer.Write(ToInteger<std::int64_t>(value));
      break;
    case RosPrimitive::kUint64:
      writer.Write(ToInteger<std::uint64_t>(value));
      break;
    case RosPrimitive::kFloat32:
      writer.Write(static_cast<float>(value));
      break;
    default:
      writer.Write(value);
      break;  // kFloat64
  }
}

class Encoder {
 public:
  Encoder(const std::vector<Plan>& plans, const std::vector<const Column*>& bound)
      : plans_(plans), bound_(bound) {}

  // `row` < 0 encodes defaults (sequence elements, which have no columns).
  void Run(const Plan& plan, std::ptrdiff_t row, Writer& writer) const {
    for (const Step& step : plan) {
      switch (step.op) {
        case Step::Op::kNumber:
          for (std::uint32_t i = 0; i < step.count; ++i) {
            WriteNumber(writer, step.primitive, Number(step.column, i, row));
          }
          break;
        case Step::Op::kString:
          for (std::uint32_t i = 0; i < step.count; ++i) {
            const std::string_view text = Text(step.column, i, row);
            writer.Write(static_cast<std::uint32_t>(text.size() + 1));  // length counts the NUL
            writer.Bytes(text);
            writer.Bytes(std::string_view("\0", 1));
          }
          break;
        case Step::Op::kWString:
          for (std::uint32_t i = 0; i < step.count; ++i) {
            const std::vector<std::uint32_t> codes = Utf8CodePoints(Text(step.column, i, row));
            writer.Write(static_cast<std::uint32_t>(codes.size()));
            for (std::uint32_t code : codes) writer.Write(code);
          }
          break;
        case Step::Op::kSequence: {
          const double wanted = Number(step.column, 0, row);
          std::uint32_t count = std::isnan(wanted) ? 0 : ToInteger<std::uint32_t>(wanted);
          count = std::min(count, kMaxEncodedElements);
          if (step.bound > 0) count = std::min(count, step.bound);
          writer.Write(count);
          if (count == 0) break;
          if (step.element_plan < 0) {
            for (std::uint32_t i = 0; i < count; ++i) WriteNumber(writer, step.primitive, 0.0);
          } else {
            for (std::uint32_t i = 0; i < count; ++i) {
              Run(plans_[static_cast<std::size_t>(step.element_plan)], -1, writer);
            }
          }
          break;
        }
      }
    }
  }

 private:
  double Number(int column, std::uint32_t i, std::ptrdiff_t row) const {
    if (row < 0 || column < 0) return 0.0;
    const Column* c = bound_[static_cast<std::size_t>(column) + i];
    if (c == nullptr || static_cast<std::size_t>(row) >= c->numbers.size()) return 0.0;
    const double value = c->numbers[static_cast<std::size_t>(row)];
    return std::isnan(value) ? 0.0 : value;
  }
  std::string_view Text(int column, std::uint32_t i, std::ptrdiff_t row) const {
    if (row < 0 || column < 0) return {};
    const Column* c = bound_[static_cast<std::size_t>(column) + i];
    if (c == nullptr || static_cast<std::size_t>(row) >= c->texts.size()) return {};
    return c->texts[static_cast<std::size_t>(row)];
  }

  const std::vector<Plan>& plans_;
  const std::vector<const Column*>& bound_;
};

bool IsStringPrimitive(RosPrimitive p) {
  return p == RosPrimitive::kString || p == RosPrimitive::kWString;
}

}  // namespace

CdrCodec::CdrCodec(const MessageRegistry& registry, std::string_view type)
    : type_(NormaliseRosTypeName(type)) {
  registry.CheckComplete(type_);
  plans_.emplace_back();
  Plan plan;
  CompilePlan(registry, registry.Get(type_), "", /*keep=*/true, 0, plan);
  plans_[0] = std::move(plan);
}

int CdrCodec::AddColumn(const std::string& name, Column::Kind kind, bool keep) {
  if (!keep) return -1;
  if (columns_.size() >= kMaxColumns) {
    throw Error("message type " + type_ + " needs more than " + std::to_string(kMaxColumns) +
                " columns (at field " + name + "): too large to flatten");
  }
  columns_.push_back({name, kind});
  return static_cast<int>(columns_.size()) - 1;
}

void CdrCodec::CountCompiled(std::size_t steps, const std::string& name) {
  compiled_fields_ += steps;
  if (compiled_fields_ > kMaxCompiledFields) {
    throw Error("message type " + type_ + " needs more than " + std::to_string(kMaxCompiledFields) +
                " decode steps (at field " + name + "): too large to compile");
  }
}

void CdrCodec::CompilePlan(const MessageRegistry& registry, const MessageSpec& spec,
                           const std::string& prefix, bool keep, int depth, Plan& plan) {
  if (depth > kMaxNesting) {
    throw Error("message type " + type_ + ": nesting deeper than " + std::to_string(kMaxNesting) +
                " levels (recursive definition?) at " + spec.full_name);
  }
  if (spec.fields.empty()) {
    // ROS2 gives an empty message one uint8 member (structure_needs_at_least_one_member).
    Step step;
    step.primitive = RosPrimitive::kUint8;
    step.size = 1;
    plan.push_back(step);
    return;
  }
  for (const FieldSpec& field : spec.fields) {
    AddField(registry, field, prefix + field.name, keep, depth, plan);
  }
}

void CdrCodec::AddField(const MessageRegistry& registry, const FieldSpec& field,
                        const std::string& name, bool keep, int depth, Plan& plan) {
  CountCompiled(1, name);
  const bool sequence =
      field.array == RosArrayKind::kVariable || field.array == RosArrayKind::kBounded;
  const std::uint32_t copies = field.array == RosArrayKind::kFixed ? field.array_size : 1;
  auto element_name = [&](std::uint32_t i) {
    return field.array == RosArrayKind::kFixed ? name + "[" + std::to_string(i) + "]" : name;
  };

  if (sequence) {
    Step step;
    step.op = Step::Op::kSequence;
    step.bound = field.array == RosArrayKind::kBounded ? field.array_size : 0;
    step.column = AddColumn(name + ".size", Column::Kind::kNumber, keep);
    if (IsRosNumeric(field.primitive)) {
      step.primitive = field.primitive;
      step.size = static_cast<std::uint8_t>(RosPrimitiveSize(field.primitive));
      step.min_element_bytes = step.size;
    } else {
      FieldSpec element = field;
      element.array = RosArrayKind::kNone;
      element.array_size = 0;
      Plan element_plan;
      AddField(registry, element, name, /*keep=*/false, depth + 1, element_plan);
      step.min_element_bytes = MinBytes(element_plan);
      step.element_plan = static_cast<int>(plans_.size());
      plans_.push_back(std::move(element_plan));
    }
    plan.push_back(step);
    return;
  }

  if (field.primitive == RosPrimitive::kMessage) {
    const MessageSpec& nested = registry.Get(field.message_type);
    for (std::uint32_t i = 0; i < copies; ++i) {
      CompilePlan(registry, nested, element_name(i) + ".", keep, depth + 1, plan);
    }
    return;
  }
  if (field.primitive == RosPrimitive::kTime || field.primitive == RosPrimitive::kDuration) {
    // ROS1 time: uint32 secs, uint32 nsecs; duration: int32 secs, int32 nsecs.
    const RosPrimitive part =
        field.primitive == RosPrimitive::kTime ? RosPrimitive::kUint32 : RosPrimitive::kInt32;
    CountCompiled(copies, name);
    for (std::uint32_t i = 0; i < copies; ++i) {
      for (const char* suffix : {".secs", ".nsecs"}) {
        Step step;
        step.primitive = part;
        step.size = 4;
        step.column = AddColumn(element_name(i) + suffix, Column::Kind::kNumber, keep);
        plan.push_back(step);
      }
    }
    return;
  }
  Step step;
  step.count = copies;
  if (IsStringPrimitive(field.primitive)) {
    step.op = field.primitive == RosPrimitive::kString ? Step::Op::kString : Step::Op::kWString;
    step.bound = field.string_bound;
  } else {
    step.primitive = field.primitive;
    step.size = static_cast<std::uint8_t>(RosPrimitiveSize(field.primitive));
  }
  const Column::Kind kind =
      IsStringPrimitive(field.primitive) ? Column::Kind::kText : Column::Kind::kNumber;
  // Inside sequence elements nothing is kept: one step covers every copy.
  for (std::uint32_t i = 0; keep && i < copies; ++i) {
    const int column = AddColumn(element_name(i), kind, keep);
    if (i == 0) step.column = column;
  }
  if (copies > 0) plan.push_back(step);
}

std::uint32_t CdrCodec::MinBytes(const Plan& plan) const {
  std::uint64_t total = 0;
  for (const Step& step : plan) {
    switch (step.op) {
      case Step::Op::kNumber:
        total += std::uint64_t{step.count} * step.size;
        break;
      case Step::Op::kString:
      case Step::Op::kWString:
      case Step::Op::kSequence:
        total += std::uint64_t{step.count} * 4;
        break;
    }
  }
  return static_cast<std::uint32_t>(std::min<std::uint64_t>(total, 1u << 30));
}

void CdrCodec::PrepareTable(MessageTable& table) const {
  if (!table.columns.empty()) {
    throw Error("internal: CdrCodec::PrepareTable needs an empty table (" + table.topic + ")");
  }
  table.columns.reserve(columns_.size());
  for (const ColumnSpec& spec : columns_) {
    Column column;
    column.name = spec.name;
    column.kind = spec.kind;
    table.columns.push_back(std::move(column));
  }
}

bool CdrCodec::AppendRow(std::string_view bytes, TimeNs record_time_ns, MessageTable& table,
                         std::string* error) const {
  std::size_t origin = 0;
  bool swap = false;
  {
    if (bytes.size() < 4) {
      if (error != nullptr)
        *error = "message of " + std::to_string(bytes.size()) +
                 " bytes has no 4-byte CDR encapsulation header";
      return false;
    }
    const auto b0 = static_cast<unsigned char>(bytes[0]);
    const auto b1 = static_cast<unsigned char>(bytes[1]);
    if (b0 != 0 || b1 > 1) {
      if (error != nullptr) {
        const unsigned id = (unsigned{b0} << 8) | b1;
        *error = "CDR encapsulation 0x" + std::string(1, "0123456789abcdef"[(id >> 12) & 15]) +
                 "0123456789abcdef"[(id >> 8) & 15] + "0123456789abcdef"[(id >> 4) & 15] +
                 "0123456789abcdef"[id & 15] +
                 (id == 2 || id == 3 ? " (PL_CDR, parameter list)" : "") +
                 " is not supported: only CDR_BE (0x0000) and CDR_LE (0x0001)";
      }
      return false;
    }
    const bool little = b1 == 1;
    swap = little != HostIsLittleEndian();
    origin = 4;
  }
  const std::size_t rows = table.record_time_ns.size();
  Reader reader(bytes, origin, swap, error);
  Decoder decoder(plans_, table.columns.data());
  if (!decoder.Run(plans_[0], reader)) {
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kNumber) {
        column.numbers.resize(std::min(column.numbers.size(), rows));
      } else {
        column.texts.resize(std::min(column.texts.size(), rows));
      }
    }
    return false;
  }
  table.record_time_ns.push_back(record_time_ns);
  return true;
}

CdrCodec::RowEncoder CdrCodec::BindForEncoding(const MessageTable& table) const {
  std::vector<const Column*> bound;
  bound.reserve(columns_.size());
  for (const ColumnSpec& spec : columns_) {
    const Column* column = table.Find(spec.name);
    bound.push_back(column != nullptr && column->kind == spec.kind ? column : nullptr);
  }
  return RowEncoder(*this, std::move(bound));
}

void CdrCodec::RowEncoder::Encode(std::size_t row, std::string* out) const {
  const std::size_t start = out->size();
  out->append("\x00\x01\x00\x00", 4);  // CDR_LE, options 0
  Writer writer(out, start + 4);
  Encoder encoder(codec_->plans_, bound_);
  encoder.Run(codec_->plans_[0], static_cast<std::ptrdiff_t>(row), writer);
  writer.Align(4);  // rmw pads a message to a multiple of 4 bytes
}

}  // namespace nav
