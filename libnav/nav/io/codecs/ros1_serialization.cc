#include "nav/io/codecs/ros1_serialization.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "nav/core/error.h"

namespace nav {

enum class Ros1Op : std::uint8_t {
  kBool,
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kInt64,
  kUint64,
  kFloat32,
  kFloat64,
  kString,
  kSequence,   // uint32 count, then elements (fixed size, or a skip program each)
  kSkipBytes,  // skip program only: `element_size` bytes of fixed-size fields
};

struct Ros1Step {
  Ros1Op op = Ros1Op::kFloat64;
  std::int32_t column = -1;  // table column, -1 = not kept (skip programs, absent when encoding)
  std::uint32_t program = kNoProgram;  // kSequence: element program, kNoProgram = fixed size
  std::uint32_t element_size = 0;      // kSequence: fixed element size; kSkipBytes: byte count
  std::uint32_t element_min = 0;       // kSequence: smallest element size (length bound)
  std::uint32_t name = 0;              // index of the field path (errors)
  // On the first step of a run of fixed-size numbers (MarkFixedRuns): the run's steps and bytes,
  // so that the decoder checks the bytes left once per run instead of once per field.
  std::uint32_t run_steps = 0;
  std::uint32_t run_bytes = 0;

  static constexpr std::uint32_t kNoProgram = 0xffffffffu;
};

namespace {

// (Columns are looked up by name while compiling, so this also bounds the compile time.)
constexpr std::size_t kMaxColumns = 10000;
// Steps (kept or skipped fields, array elements) a type may compile to: a definition declaring
// fixed arrays of billions of variable-size elements is rejected before it is expanded.
constexpr std::size_t kMaxSteps = 1000000;
// Minimum sizes saturate here (far above any 4 GiB message; no overflow when added).
constexpr std::size_t kSizeCap = std::size_t{1} << 40;

Ros1Op OpOf(RosPrimitive primitive) {
  switch (primitive) {
    case RosPrimitive::kBool:
      return Ros1Op::kBool;
    case RosPrimitive::kInt8:
      return Ros1Op::kInt8;
    case RosPrimitive::kUint8:
      return Ros1Op::kUint8;
    case RosPrimitive::kInt16:
      return Ros1Op::kInt16;
    case RosPrimitive::kUint16:
      return Ros1Op::kUint16;
    case RosPrimitive::kInt32:
      return Ros1Op::kInt32;
    case RosPrimitive::kUint32:
      return Ros1Op::kUint32;
    case RosPrimitive::kInt64:
      return Ros1Op::kInt64;
    case RosPrimitive::kUint64:
      return Ros1Op::kUint64;
    case RosPrimitive::kFloat32:
      return Ros1Op::kFloat32;
    case RosPrimitive::kFloat64:
      return Ros1Op::kFloat64;
    default:
      return Ros1Op::kString;
  }
}

std::size_t OpSize(Ros1Op op) {
  switch (op) {
    case Ros1Op::kBool:
    case Ros1Op::kInt8:
    case Ros1Op::kUint8:
      return 1;
    case Ros1Op::kInt16:
    case Ros1Op::kUint16:
      return 2;
    case Ros1Op::kInt32:
    case Ros1Op::kUint32:
    case Ros1Op::kFloat32:
      return 4;
    case Ros1Op::kInt64:
    case Ros1Op::kUint64:
    case Ros1Op::kFloat64:
      return 8;
    default:
      return 0;
  }
}

// Serialised size facts of a type: the smallest size, and whether every message has that size.
struct SizeInfo {
  std::uint64_t min = 0;
  bool fixed = true;
};

// Walks a type and emits steps. Decoding creates columns in the table; encoding looks them up.
class Compiler {
 public:
  enum class Mode { kDecode, kEncode };

  Compiler(const MessageRegistry& registry, Mode mode, MessageTable* decode_table,
           const MessageTable* encode_table)
      : registry_(registry),
        mode_(mode),
        decode_table_(decode_table),
        encode_table_(encode_table) {}

  std::vector<std::vector<Ros1Step>> programs;
  std::vector<std::string> names;
  std::size_t column_count = 0;

  void CompileMessage(const MessageSpec& spec, const std::string& prefix,
                      std::vector<Ros1Step>& steps) {
    for (const FieldSpec& field : spec.fields) {
      const std::string path = prefix.empty() ? field.name : prefix + "." + field.name;
      if (field.array == RosArrayKind::kFixed) {
        for (std::uint32_t i = 0; i < field.array_size; ++i) {
          CompileElement(field, path + "[" + std::to_string(i) + "]", steps);
        }
      } else if (field.is_array()) {
        CompileSequence(field, path, steps);
      } else {
        CompileElement(field, path, steps);
      }
    }
  }

  SizeInfo Size(const FieldSpec& field) {
    SizeInfo element;
    if (field.primitive == RosPrimitive::kMessage) {
      element = Size(registry_.Get(field.message_type));
    } else if (field.primitive == RosPrimitive::kString ||
               field.primitive == RosPrimitive::kWString) {
      element = {4, false};
    } else {
      element = {RosPrimitiveSize(field.primitive), true};
    }
    if (field.array == RosArrayKind::kFixed) {
      // Saturated at kSizeCap so that nested fixed arrays cannot wrap around.
      const std::size_t n = std::max<std::size_t>(field.array_size, 1);
      return {element.min > kSizeCap / n ? kSizeCap : element.min * field.array_size,
              element.fixed};
    }
    if (field.is_array()) return {4, false};
    return element;
  }

  SizeInfo Size(const MessageSpec& spec) {
    SizeInfo total;
    for (const FieldSpec& field : spec.fields) {
      const SizeInfo size = Size(field);
      total.min = std::min(kSizeCap, total.min + size.min);
      total.fixed = total.fixed && size.fixed;
    }
    return total;
  }

 private:
  std::uint32_t Name(const std::string& path) {
    if (names.size() >= kMaxSteps) {
      throw Error("message type needs more than " + std::to_string(kMaxSteps) +
                  " decode steps (at field " + path + "): too large to compile");
    }
    names.push_back(path);
    return static_cast<std::uint32_t>(names.size() - 1);
  }

  std::int32_t ColumnFor(const std::string& path, Column::Kind kind) {
    ++column_count;
    if (column_count > kMaxColumns) {
      throw Error("message type needs more than " + std::to_string(kMaxColumns) +
                  " columns (at field " + path + "): too large to flatten");
    }
    if (mode_ == Mode::kDecode) {
      const Column* existing = decode_table_->Find(path);
      if (existing != nullptr && existing->kind != kind) {
        throw Error("column " + path + " of topic " + decode_table_->topic +
                    " is both text and number in different definitions");
      }
      decode_table_->GetOrAdd(path, kind);
      const Column* column = decode_table_->Find(path);
      return static_cast<std::int32_t>(column - decode_table_->columns.data());
    }
    const Column* column = encode_table_->Find(path);
    return column == nullptr ? -1
                             : static_cast<std::int32_t>(column - encode_table_->columns.data());
  }

  void Emit(std::vector<Ros1Step>& steps, Ros1Op op, const std::string& path, Column::Kind kind) {
    Ros1Step step;
    step.op = op;
    step.name = Name(path);
    step.column = ColumnFor(path, kind);
    steps.push_back(step);
  }

  // One value of the field's base type (an array element or a plain field).
  void CompileElement(const FieldSpec& field, const std::string& path,
                      std::vector<Ros1Step>& steps) {
    switch (field.primitive) {
      case RosPrimitive::kMessage:
        CompileMessage(registry_.Get(field.message_type), path, steps);
        return;
      case RosPrimitive::kTime:
        Emit(steps, Ros1Op::kUint32, path + ".secs", Column::Kind::kNumber);
        Emit(steps, Ros1Op::kUint32, path + ".nsecs", Column::Kind::kNumber);
        return;
      case RosPrimitive::kDuration:
        Emit(steps, Ros1Op::kInt32, path + ".secs", Column::Kind::kNumber);
        Emit(steps, Ros1Op::kInt32, path + ".nsecs", Column::Kind::kNumber);
        return;
      case RosPrimitive::kString:
        Emit(steps, Ros1Op::kString, path, Column::Kind::kText);
        return;
      case RosPrimitive::kWString:
        throw Error("field " + path + ": wstring has no ROS1 serialisation");
      default:
        Emit(steps, OpOf(field.primitive), path, Column::Kind::kNumber);
        return;
    }
  }

  void CompileSequence(const FieldSpec& field, const std::string& path,
                       std::vector<Ros1Step>& steps) {
    FieldSpec element = field;
    element.array = RosArrayKind::kNone;
    const SizeInfo size = Size(element);
    if (size.min > 0xffffffffu) throw Error("field " + path + ": element too large");
    Ros1Step step;
    step.op = Ros1Op::kSequence;
    step.name = Name(path);
    step.column = ColumnFor(path + ".size", Column::Kind::kNumber);
    step.element_min = static_cast<std::uint32_t>(size.min);
    if (size.fixed) {
      step.element_size = static_cast<std::uint32_t>(size.min);
    } else if (mode_ == Mode::kDecode) {
      std::vector<Ros1Step> program;
      CompileSkip(element, path + "[]", program);
      programs.push_back(std::move(program));
      step.program = static_cast<std::uint32_t>(programs.size() - 1);
    }
    steps.push_back(step);
  }

  // Steps that validate and skip one value without keeping it.
  void CompileSkip(const FieldSpec& field, const std::string& path, std::vector<Ros1Step>& steps) {
    const SizeInfo size = Size(field);
    if (size.fixed) {
      if (size.min > 0xffffffffu) throw Error("field " + path + ": fixed size too large");
      if (size.min > 0) {
        if (!steps.empty() && steps.back().op == Ros1Op::kSkipBytes &&
            steps.back().element_size + size.min <= 0xffffffffu) {
          steps.back().element_size += static_cast<std::uint32_t>(size.min);
        } else {
          Ros1Step step;
          step.op = Ros1Op::kSkipBytes;
          step.element_size = static_cast<std::uint32_t>(size.min);
          step.name = Name(path);
          steps.push_back(step);
        }
      }
      return;
    }
    if (field.array == RosArrayKind::kFixed) {
      FieldSpec element = field;
      element.array = RosArrayKind::kNone;
      for (std::uint32_t i = 0; i < field.array_size; ++i) CompileSkip(element, path, steps);
      return;
    }
    if (field.is_array()) {
      FieldSpec element = field;
      element.array = RosArrayKind::kNone;
      const SizeInfo element_size = Size(element);
      Ros1Step step;
      step.op = Ros1Op::kSequence;
      step.name = Name(path);
      step.element_min = static_cast<std::uint32_t>(element_size.min);
      if (element_size.fixed) {
        step.element_size = step.element_min;
      } else {
        std::vector<Ros1Step> program;
        CompileSkip(element, path + "[]", program);
        programs.push_back(std::move(program));
        step.program = static_cast<std::uint32_t>(programs.size() - 1);
      }
      steps.push_back(step);
      return;
    }
    if (field.primitive == RosPrimitive::kString) {
      Ros1Step step;
      step.op = Ros1Op::kString;
      step.name = Name(path);
      steps.push_back(step);
      return;
    }
    for (const FieldSpec& sub : registry_.Get(field.message_type).fields) {
      CompileSkip(sub, path + "." + sub.name, steps);
    }
  }

  const MessageRegistry& registry_;
  Mode mode_;
  MessageTable* decode_table_;
  const MessageTable* encode_table_;
};

// Sets run_steps / run_bytes on the first step of every run of consecutive fixed-size numbers.
void MarkFixedRuns(std::vector<Ros1Step>& steps) {
  std::size_t i = 0;
  while (i < steps.size()) {
    if (OpSize(steps[i].op) == 0) {
      ++i;
      continue;
    }
    std::size_t j = i;
    std::uint32_t bytes = 0;
    while (j < steps.size() && OpSize(steps[j].op) > 0) bytes += OpSize(steps[j++].op);
    steps[i].run_steps = static_cast<std::uint32_t>(j - i);
    steps[i].run_bytes = bytes;
    i = j;
  }
}

template <typename T>
T Load(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// Executes steps over [p, end). Returns nullptr on success, else fills `error`.
class Runner {
 public:
  Runner(const char* begin, const char* end, std::vector<Column>& columns,
         const std::vector<std::vector<Ros1Step>>& programs, const std::vector<std::string>& names)
      : begin_(begin), end_(end), columns_(columns), programs_(programs), names_(names) {}

  bool Run(const std::vector<Ros1Step>& steps, const char*& p, std::string* error) const {
    const Ros1Step* next = steps.data();
    const Ros1Step* const last = next + steps.size();
    while (next != last) {
      const std::size_t left = static_cast<std::size_t>(end_ - p);
      if (next->run_steps > 0 && left >= next->run_bytes) {
        // A run of fixed-size numbers that the bytes left hold: no check per field.
        for (const Ros1Step* stop = next + next->run_steps; next != stop; ++next) {
          if (next->column >= 0) {
            const double value = Number(next->op, p);  // an lvalue: push_back inlines
            columns_[next->column].numbers.push_back(value);
          }
          p += OpSize(next->op);
        }
        continue;
      }
      const Ros1Step& step = *next++;
      const std::size_t size = OpSize(step.op);
      if (size > 0) {
        if (left < size) return Short(step, p, size, error);
        if (step.column >= 0) {
          const double value = Number(step.op, p);
          columns_[step.column].numbers.push_back(value);
        }
        p += size;
        continue;
      }
      switch (step.op) {
        case Ros1Op::kString: {
          if (left < 4) return Short(step, p, 4, error);
          const std::uint32_t length = Load<std::uint32_t>(p);
          if (length > left - 4) {
            return Fail(error, "string field " + names_[step.name] + " at byte " + Offset(p) +
                                   " claims " + std::to_string(length) + " bytes but only " +
                                   std::to_string(left - 4) + " remain");
          }
          if (step.column >= 0) columns_[step.column].texts.emplace_back(p + 4, length);
          p += 4 + length;
          break;
        }
        case Ros1Op::kSkipBytes:
          if (left < step.element_size) return Short(step, p, step.element_size, error);
          p += step.element_size;
          break;
        case Ros1Op::kSequence:
          if (!RunSequence(step, p, error)) return false;
          break;
        default:
          break;
      }
    }
    return true;
  }

 private:
  bool RunSequence(const Ros1Step& step, const char*& p, std::string* error) const {
    const std::size_t left = static_cast<std::size_t>(end_ - p);
    if (left < 4) return Short(step, p, 4, error);
    const std::uint64_t count = Load<std::uint32_t>(p);
    // Every element takes at least element_min bytes: bound the count before looping.
    const std::uint64_t per_element = step.element_min == 0 ? 0 : step.element_min;
    if (count * per_element > left - 4 || (per_element == 0 && count > left + 65536)) {
      return Fail(error, "variable array " + names_[step.name] + " at byte " + Offset(p) +
                             " claims " + std::to_string(count) + " elements of at least " +
                             std::to_string(per_element) + " bytes but only " +
                             std::to_string(left - 4) + " bytes remain");
    }
    if (step.column >= 0) {
      const double value = static_cast<double>(count);
      columns_[step.column].numbers.push_back(value);
    }
    p += 4;
    if (step.program == Ros1Step::kNoProgram) {
      p += count * step.element_size;
      return true;
    }
    const std::vector<Ros1Step>& program = programs_[step.program];
    for (std::uint64_t i = 0; i < count; ++i) {
      if (!Run(program, p, error)) return false;
    }
    return true;
  }

  static double Number(Ros1Op op, const char* p) {
    switch (op) {
      case Ros1Op::kBool:
        return *p != 0 ? 1.0 : 0.0;
      case Ros1Op::kInt8:
        return Load<std::int8_t>(p);
      case Ros1Op::kUint8:
        return Load<std::uint8_t>(p);
      case Ros1Op::kInt16:
        return Load<std::int16_t>(p);
      case Ros1Op::kUint16:
        return Load<std::uint16_t>(p);
      case Ros1Op::kInt32:
        return Load<std::int32_t>(p);
      case Ros1Op::kUint32:
        return Load<std::uint32_t>(p);
      case Ros1Op::kInt64:
        return static_cast<double>(Load<std::int64_t>(p));
      case Ros1Op::kUint64:
        return static_cast<double>(Load<std::uint64_t>(p));
      case Ros1Op::kFloat32:
        return Load<float>(p);
      case Ros1Op::kFloat64:
        return Load<double>(p);
      default:
        return kNaN;
    }
  }

  std::string Offset(const char* p) const { return std::to_string(p - begin_); }

  bool Short(const Ros1Step& step, const char* p, std::size_t needed, std::string* error) const {
    return Fail(error, "field " + names_[step.name] + " at byte " + Offset(p) + " needs " +
                           std::to_string(needed) + " bytes but the message ends after " +
                           std::to_string(end_ - begin_));
  }

  static bool Fail(std::string* error, std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  }

  const char* begin_;
  const char* end_;
  std::vector<Column>& columns_;
  const std::vector<std::vector<Ros1Step>>& programs_;
  const std::vector<std::string>& names_;
};

void Put(std::string* out, const void* data, std::size_t size) {
  out->append(static_cast<const char*>(data), size);
}

template <typename T>
void PutInteger(std::string* out, double value) {
  // Round to the nearest integer and clamp to the type's range; NaN encodes 0.
  T result = 0;
  if (std::isfinite(value)) {
    const double rounded = std::nearbyint(value);
    if (rounded <= static_cast<double>(std::numeric_limits<T>::lowest())) {
      result = std::numeric_limits<T>::lowest();
    } else if (rounded >= static_cast<double>(std::numeric_limits<T>::max())) {
      result = std::numeric_limits<T>::max();
    } else {
      result = static_cast<T>(rounded);
    }
  }
  Put(out, &result, sizeof(T));
}

double NumberAt(const Column& column, std::size_t row) {
  if (column.kind == Column::Kind::kNumber) {
    return row < column.numbers.size() ? column.numbers[row] : 0.0;
  }
  if (row >= column.texts.size()) return 0.0;
  char* end = nullptr;
  const double value = std::strtod(column.texts[row].c_str(), &end);
  return end == column.texts[row].c_str() ? 0.0 : value;
}

std::string TextAt(const Column& column, std::size_t row) {
  if (column.kind == Column::Kind::kText) {
    return row < column.texts.size() ? column.texts[row] : std::string();
  }
  if (row >= column.numbers.size() || std::isnan(column.numbers[row])) return std::string();
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", column.numbers[row]);
  return buffer;
}

}  // namespace

Ros1Decoder::Ros1Decoder(const MessageRegistry& registry, std::string_view type,
                         MessageTable& table) {
  registry.CheckComplete(type);
  Compiler compiler(registry, Compiler::Mode::kDecode, &table, nullptr);
  const MessageSpec& spec = registry.Get(type);
  compiler.CompileMessage(spec, "", steps_);
  MarkFixedRuns(steps_);
  for (std::vector<Ros1Step>& program : compiler.programs) MarkFixedRuns(program);
  element_programs_ = std::move(compiler.programs);
  step_names_ = std::move(compiler.names);
  column_count_ = compiler.column_count;
  min_size_ = compiler.Size(spec).min;
}

Ros1Decoder::~Ros1Decoder() = default;
Ros1Decoder::Ros1Decoder(Ros1Decoder&&) noexcept = default;
Ros1Decoder& Ros1Decoder::operator=(Ros1Decoder&&) noexcept = default;

bool Ros1Decoder::Decode(std::string_view bytes, MessageTable& table, std::string* error) const {
  const std::size_t rows = table.size();
  const char* p = bytes.data();
  const char* end = bytes.data() + bytes.size();
  Runner runner(bytes.data(), end, table.columns, element_programs_, step_names_);
  bool ok = runner.Run(steps_, p, error);
  if (ok && p != end) {
    ok = false;
    if (error != nullptr) {
      *error = std::to_string(end - p) + " bytes left over after the last field (message of " +
               std::to_string(bytes.size()) + " bytes): the definition does not match the data";
    }
  }
  if (!ok) {
    // Undo the partial row.
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kNumber && column.numbers.size() > rows) {
        column.numbers.resize(rows);
      } else if (column.kind == Column::Kind::kText && column.texts.size() > rows) {
        column.texts.resize(rows);
      }
    }
    return false;
  }
  if (table.columns.size() != column_count_) {
    // Columns of other definitions on the same topic: this message has no value for them.
    for (Column& column : table.columns) {
      if (column.size() > rows) continue;
      if (column.kind == Column::Kind::kNumber) {
        column.numbers.push_back(kNaN);
      } else {
        column.texts.emplace_back();
      }
    }
  }
  return true;
}

Ros1Encoder::Ros1Encoder(const MessageRegistry& registry, std::string_view type,
                         const MessageTable& table) {
  registry.CheckComplete(type);
  Compiler compiler(registry, Compiler::Mode::kEncode, nullptr, &table);
  compiler.CompileMessage(registry.Get(type), "", steps_);
}

Ros1Encoder::~Ros1Encoder() = default;
Ros1Encoder::Ros1Encoder(Ros1Encoder&&) noexcept = default;
Ros1Encoder& Ros1Encoder::operator=(Ros1Encoder&&) noexcept = default;

void Ros1Encoder::Encode(const MessageTable& table, std::size_t row, std::string* out) const {
  for (const Ros1Step& step : steps_) {
    const Column* column = step.column >= 0 ? &table.columns[step.column] : nullptr;
    if (step.op == Ros1Op::kString) {
      const std::string text = column == nullptr ? std::string() : TextAt(*column, row);
      const std::uint32_t length = static_cast<std::uint32_t>(text.size());
      Put(out, &length, 4);
      out->append(text);
      continue;
    }
    const double value = column == nullptr ? 0.0 : NumberAt(*column, row);
    switch (step.op) {
      case Ros1Op::kBool: {
        const std::uint8_t flag = std::isfinite(value) && value != 0.0 ? 1 : 0;
        Put(out, &flag, 1);
        break;
      }
      case Ros1Op::kInt8:
        PutInteger<std::int8_t>(out, value);
        break;
      case Ros1Op::kUint8:
        PutInteger<std::uint8_t>(out, value);
        break;
      case Ros1Op::kInt16:
        PutInteger<std::int16_t>(out, value);
        break;
      case Ros1Op::kUint16:
        PutInteger<std::uint16_t>(out, value);
        break;
      case Ros1Op::kInt32:
        PutInteger<std::int32_t>(out, value);
        break;
      case Ros1Op::kUint32:
        PutInteger<std::uint32_t>(out, value);
        break;
      case Ros1Op::kInt64:
        PutInteger<std::int64_t>(out, value);
        break;
      case Ros1Op::kUint64:
        PutInteger<std::uint64_t>(out, value);
        break;
      case Ros1Op::kFloat32: {
        const float single = static_cast<float>(value);
        Put(out, &single, 4);
        break;
      }
      case Ros1Op::kFloat64:
        Put(out, &value, 8);
        break;
      case Ros1Op::kSequence: {
        // The elements are not kept in tables: write <name>.size zero elements, which is the
        // valid serialisation of a zero / empty element of any type.
        double count_value = value;
        if (!std::isfinite(count_value) || count_value < 0) count_value = 0;
        const std::uint32_t count =
            static_cast<std::uint32_t>(std::min(count_value, 16777216.0));  // 2^24 elements max
        Put(out, &count, 4);
        out->append(static_cast<std::size_t>(count) * step.element_min, '\0');
        break;
      }
      default:
        break;
    }
  }
}

}  // namespace nav
