#pragma once
// The values of a topological collection (its topological chains): one FieldTable
// per dimension, the symbol table, the declared record types, and the policies
// that say what happens to values when cells merge or split.
#include <array>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/values/field_table.hpp"
#include "topocoll/values/record.hpp"
#include "topocoll/values/symbols.hpp"

namespace topocoll {

namespace detail {
struct ValuesEditAccess;
}  // namespace detail

/// What a field becomes when two cells merge into one (survivor s, absorbed a).
/// Where only one of the two has the field, the merged cell takes that value.
enum class MergeRule : std::uint8_t {
  average,  ///< weighted mean: a cell that already absorbed k cells weighs k+1 (float, vec)
  sum,      ///< s + a (float, vec, int64)
  min,      ///< componentwise min (float, vec, int64, bool = and)
  max,      ///< componentwise max (float, vec, int64, bool = or)
  keep,     ///< the survivor's value (any type)
};

/// What a field becomes when a cell splits into two (source, created).
enum class SplitRule : std::uint8_t {
  copy,    ///< both cells hold the source value (any type)
  divide,  ///< both hold half of it: extensive quantities such as mass (float, vec)
  absent,  ///< the created cell does not have the field
};

struct FieldPolicy {
  MergeRule merge = MergeRule::keep;
  SplitRule split = SplitRule::copy;
};

std::string_view name(MergeRule rule);
std::string_view name(SplitRule rule);
/// Parse the names above ("average", "sum", "min", "max", "keep"; "copy", "divide",
/// "absent"); ValueError otherwise.
MergeRule parse_merge_rule(std::string_view text);
SplitRule parse_split_rule(std::string_view text);

/// The default policy: float64 and vec fields merge by average, every other type
/// keeps the survivor's value; all fields split by copy.
FieldPolicy default_policy(FieldType type);

class Values {
 public:
  explicit Values(int dimension = 3, const Counts& rows = {});

  int dimension() const { return dimension_; }
  /// The fields of dimension d; IndexError outside 0..dimension().
  FieldTable& table(int d);
  const FieldTable& table(int d) const;

  SymbolTable& symbols() { return symbols_; }
  const SymbolTable& symbols() const { return symbols_; }
  RecordTypes& record_types() { return record_types_; }
  const RecordTypes& record_types() const { return record_types_; }

  /// The value of cell (d, c): its present fields.
  Record record(int d, CellId c) const;
  /// Fusion into the cell: value(d,c) <- value(d,c) + r. Fields of r that the
  /// dimension lacks are added, absent on the other cells: adding a field
  /// allocates its column for every row of the dimension (O(rows)); otherwise
  /// O(fields of r).
  void fuse(int d, CellId c, const Record& r);
  /// value(d,c) <- r: fields not in r become absent on this cell.
  void replace(int d, CellId c, const Record& r);
  /// Writes one field of one cell; TypeError if the value does not fit the column.
  void set(int d, CellId c, std::string_view field, const Value& value);
  /// Reads one field of one cell; KeyError if the field is absent there.
  Value get(int d, CellId c, std::string_view field) const;

  /// True if cell (d, c) holds every field of the record type with its type.
  bool is_a(int d, CellId c, const RecordType& type) const;
  bool is_a(int d, CellId c, std::string_view type_name) const;

  /// Merge and split policies, per dimension and field.
  void set_policy(int d, const std::string& field, FieldPolicy policy);
  FieldPolicy policy(int d, const Column& column) const;

  /// A hook called after the field policies on every merge (s absorbs a) or split
  /// (source -> created) of a d-cell, with the rows of the fields table.
  using MergeHook = std::function<void(FieldTable&, Index survivor, Index absorbed)>;
  using SplitHook = std::function<void(FieldTable&, Index source, Index created)>;
  void add_merge_hook(int d, MergeHook hook);
  void add_split_hook(int d, SplitHook hook);

  /// The first stored value its type cannot hold, described ("field 's' of
  /// dimension 2, cell 0: symbol id 3 is not in the symbol table (2 symbols)"), or
  /// "" if there is none: a symbol id not in the table or a cell reference out of
  /// range on a cell that has the field, a bool byte other than 0 or 1 on any row.
  /// The API's writes cannot make these; raw writes (numpy views) can, and a saved
  /// file holding them would not load. O(rows x fields).
  std::string invalid_stored_value() const;

  /// Cost: O(rows x fields): every column is copied.
  Values clone() const;

 private:
  // The edit protocol (rows appended, merged and renumbered while Complex changes
  // its topology) is the library's own: detail::ValuesEditAccess, in src/values/.
  friend struct detail::ValuesEditAccess;

  void check_cell(int d, CellId c, const char* where) const;
  /// TypeError if a field of r exists with another type; IndexError for a symbol or a
  /// cell reference out of range. Writes nothing.
  void check_record(int d, const Record& r, const char* where) const;
  void check_storable(const std::string& field, const Value& value) const;
  void write_record(int d, CellId c, const Record& r);
  void write_value(Column& column, std::size_t row, const Value& value);
  Value read_value(const Column& column, std::size_t row) const;

  int dimension_;
  std::array<FieldTable, max_dimension + 1> tables_;
  SymbolTable symbols_;
  RecordTypes record_types_;
  std::array<std::map<std::string, FieldPolicy, std::less<>>, max_dimension + 1> policies_;
  std::array<std::vector<MergeHook>, max_dimension + 1> merge_hooks_;
  std::array<std::vector<SplitHook>, max_dimension + 1> split_hooks_;
  bool editing_ = false;
  // During an edit: the weight of each merged row (1 for rows not listed).
  std::array<std::unordered_map<Index, double>, max_dimension + 1> merge_weights_;
};

}  // namespace topocoll
