#pragma once
// The fields of one dimension: named columns over the same rows (one row per cell).
// A dimension that no field uses holds no per-cell storage at all.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "topocoll/values/column.hpp"

namespace topocoll {

class FieldTable {
 public:
  FieldTable() = default;
  FieldTable(int dim, std::size_t rows) : dim_(dim), rows_(rows) {}
  FieldTable(FieldTable&&) noexcept = default;
  FieldTable& operator=(FieldTable&&) noexcept = default;

  int dim() const { return dim_; }
  std::size_t rows() const { return rows_; }
  std::size_t size() const { return columns_.size(); }
  bool empty() const { return columns_.empty(); }

  /// Adds a field, present on every cell with value zero when `present`, else absent.
  /// Throws ValueError if the name is taken (with another type) or not a valid name.
  Column& add(const std::string& name, FieldType type, bool present = true);
  /// The column, or a KeyError that lists the fields of this dimension.
  Column& get(std::string_view name);
  const Column& get(std::string_view name) const;
  /// The column, or nullptr.
  Column* find(std::string_view name);
  const Column* find(std::string_view name) const;
  /// The column, checked against the expected type (TypeError otherwise).
  Column& get(std::string_view name, FieldType expected);
  const Column& get(std::string_view name, FieldType expected) const;
  void remove(std::string_view name);
  bool contains(std::string_view name) const { return find(name) != nullptr; }

  /// Columns in declaration order.
  const std::vector<std::unique_ptr<Column>>& columns() const { return columns_; }
  std::vector<std::string> names() const;

  /// Row-level operations used by topology edits and builders.
  void resize(std::size_t rows);
  void gather(std::span<const Index> source);
  void copy_row(std::size_t from, std::size_t to);
  FieldTable clone() const;

 private:
  int dim_ = 0;
  std::size_t rows_ = 0;
  std::vector<std::unique_ptr<Column>> columns_;
};

/// Checks that a field or record name is an identifier ([A-Za-z_][A-Za-z0-9_]*).
void check_identifier(std::string_view name, const char* what);

}  // namespace topocoll
