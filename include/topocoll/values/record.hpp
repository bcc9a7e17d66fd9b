#pragma once
// Records: the value of a cell seen as a whole, the set of its present fields
// (MGS's { px = 0.0, m = 1.0 }). Kernels work on columns; records are for
// rule right-hand sides, inspection and tests.
#include <cstdint>
#include <deque>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/values/field_type.hpp"
#include "topocoll/values/symbols.hpp"

namespace topocoll {

/// A reference to a cell; id -1 means none.
struct CellRef {
  int dim = 0;
  CellId id = -1;
  friend bool operator==(const CellRef&, const CellRef&) = default;
};

using Value = std::variant<double, std::int64_t, bool, Symbol, CellRef, std::vector<double>>;

/// The field type that stores a value.
FieldType type_of(const Value& value);

class Record {
 public:
  using Entry = std::pair<std::string, Value>;
  Record() = default;
  Record(std::initializer_list<Entry> entries);

  /// Sets a field (adding it or replacing its value).
  Record& set(std::string name, Value value);
  bool has(std::string_view name) const { return find(name) != nullptr; }
  const Value* find(std::string_view name) const;
  /// The value of a field; KeyError if absent.
  const Value& at(std::string_view name) const;
  bool erase(std::string_view name);

  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  auto begin() const { return entries_.begin(); }
  auto end() const { return entries_.end(); }

  /// Asymmetric fusion r + r': all the fields of r, those of r' added or overriding.
  friend Record operator+(Record left, const Record& right);
  /// Equal when both have the same fields with equal values (order ignored).
  friend bool operator==(const Record& a, const Record& b);

 private:
  std::vector<Entry> entries_;  // declaration order
};

/// A declared record type: `record Vertex = { px:float, ..., m:float }`. A value is
/// of this type when it has (at least) all these fields with these types.
struct RecordType {
  std::string name;
  std::vector<std::pair<std::string, FieldType>> fields;

  bool matches(const Record& record) const;
};

class RecordTypes {
 public:
  /// Declares a type; redeclaring a name with other fields throws ValueError.
  const RecordType& declare(RecordType type);
  const RecordType* find(std::string_view name) const;
  const RecordType& get(std::string_view name) const;
  const std::deque<RecordType>& all() const { return types_; }

 private:
  std::deque<RecordType> types_;  // stable references
};

}  // namespace topocoll
