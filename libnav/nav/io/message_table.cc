#include "nav/io/message_table.h"

#include <algorithm>

namespace nav {

std::size_t MessageTable::size() const {
  if (!record_time_ns.empty()) return record_time_ns.size();
  std::size_t rows = 0;
  for (const Column& column : columns) rows = std::max(rows, column.size());
  return rows;
}

const Column* MessageTable::Find(std::string_view name) const {
  for (const Column& column : columns) {
    if (column.name == name) return &column;
  }
  return nullptr;
}

Column* MessageTable::Find(std::string_view name) {
  for (Column& column : columns) {
    if (column.name == name) return &column;
  }
  return nullptr;
}

Column& MessageTable::GetOrAdd(std::string_view name, Column::Kind kind) {
  if (Column* existing = Find(name)) return *existing;
  Column column;
  column.name = std::string(name);
  column.kind = kind;
  const std::size_t rows = size();
  if (kind == Column::Kind::kNumber) {
    column.numbers.assign(rows, kNaN);
  } else {
    column.texts.assign(rows, std::string());
  }
  columns.push_back(std::move(column));
  return columns.back();
}

}  // namespace nav
