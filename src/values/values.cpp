#include "topocoll/values/values.hpp"

#include <algorithm>
#include <cstring>

#include "core/check.hpp"

namespace topocoll {

std::string_view name(MergeRule rule) {
  switch (rule) {
    case MergeRule::average:
      return "average";
    case MergeRule::sum:
      return "sum";
    case MergeRule::min:
      return "min";
    case MergeRule::max:
      return "max";
    case MergeRule::keep:
      return "keep";
  }
  return "?";
}

std::string_view name(SplitRule rule) {
  switch (rule) {
    case SplitRule::copy:
      return "copy";
    case SplitRule::divide:
      return "divide";
    case SplitRule::absent:
      return "absent";
  }
  return "?";
}

MergeRule parse_merge_rule(std::string_view text) {
  for (MergeRule r : {MergeRule::average, MergeRule::sum, MergeRule::min, MergeRule::max, MergeRule::keep})
    if (name(r) == text) return r;
  TC_FAIL(ValueError, "unknown merge rule '" << text << "' (expected average, sum, min, max or keep)");
}

SplitRule parse_split_rule(std::string_view text) {
  for (SplitRule r : {SplitRule::copy, SplitRule::divide, SplitRule::absent})
    if (name(r) == text) return r;
  TC_FAIL(ValueError, "unknown split rule '" << text << "' (expected copy, divide or absent)");
}

FieldPolicy default_policy(FieldType type) {
  const bool numeric = type.kind() == FieldKind::float64 || type.kind() == FieldKind::vector;
  return FieldPolicy{numeric ? MergeRule::average : MergeRule::keep, SplitRule::copy};
}

Values::Values(int dimension, const Counts& rows) : dimension_(dimension) {
  TC_REQUIRE(dimension >= 1 && dimension <= max_dimension, ValueError,
             "Values: dimension " << dimension << " is not in 1.." << max_dimension);
  for (int d = 0; d <= max_dimension; ++d)
    tables_[d] = FieldTable(d, d <= dimension ? static_cast<std::size_t>(rows[d]) : 0);
}

FieldTable& Values::table(int d) {
  TC_REQUIRE(d >= 0 && d <= dimension_, IndexError,
             "dimension " << d << " is not in 0.." << dimension_ << " for this " << dimension_ << "-complex");
  return tables_[d];
}

const FieldTable& Values::table(int d) const {
  return const_cast<Values*>(this)->table(d);
}

void Values::check_cell(int d, CellId c, const char* where) const {
  const FieldTable& t = table(d);
  TC_REQUIRE(c >= 0 && static_cast<std::size_t>(c) < t.rows(), IndexError,
             where << ": cell id " << c << " is out of range for dimension " << d << " (there are "
                   << t.rows() << ")");
}

namespace {

/// The limits a raw write can break: the symbols interned, the cells per dimension.
struct StoredLimits {
  std::size_t symbols = 0;
  std::array<std::size_t, max_dimension + 1> cells{};
};

template <class T>
T stored(const Column& column, std::size_t row) {
  T v{};
  std::memcpy(&v, column.row_bytes(row), sizeof v);
  return v;
}

/// Why row `row` of the column holds a value its type cannot, or "" (the common case,
/// without building a string).
std::string stored_value_problem(const Column& column, std::size_t row, const StoredLimits& limits) {
  switch (column.type().kind()) {
    case FieldKind::boolean: {
      const auto b = stored<std::uint8_t>(column, row);
      if (b > 1) return "bool byte " + std::to_string(b) + " is neither 0 nor 1";
      return "";
    }
    case FieldKind::symbol: {
      const auto id = stored<std::int32_t>(column, row);
      if (!column.present(row) || (id >= 0 && static_cast<std::size_t>(id) < limits.symbols)) return "";
      return "symbol id " + std::to_string(id) + " is not in the symbol table (" +
             std::to_string(limits.symbols) + " symbols)";
    }
    case FieldKind::cell: {
      const auto id = stored<CellId>(column, row);
      const int k = column.type().cell_dim();
      const auto n = static_cast<CellId>(limits.cells[static_cast<std::size_t>(k)]);
      if (!column.present(row) || (id >= -1 && id < n)) return "";
      return "cell reference " + std::to_string(id) + " is out of range for dimension " + std::to_string(k) +
             " (-1 or 0.." + std::to_string(n - 1) + ")";
    }
    default:
      return "";
  }
}

}  // namespace

std::string Values::invalid_stored_value() const {
  StoredLimits limits;
  limits.symbols = symbols_.size();
  for (int d = 0; d <= dimension_; ++d) limits.cells[static_cast<std::size_t>(d)] = tables_[d].rows();
  for (int d = 0; d <= dimension_; ++d)
    for (const auto& column : tables_[d].columns()) {
      const FieldKind kind = column->type().kind();
      if (kind != FieldKind::boolean && kind != FieldKind::symbol && kind != FieldKind::cell) continue;
      for (std::size_t row = 0; row < column->rows(); ++row) {
        const std::string problem = stored_value_problem(*column, row, limits);
        if (!problem.empty())
          return "field '" + column->name() + "' of dimension " + std::to_string(d) + ", cell " +
                 std::to_string(row) + ": " + problem;
      }
    }
  return "";
}

Value Values::read_value(const Column& column, std::size_t row) const {
  const std::byte* p = column.row_bytes(row);
  switch (column.type().kind()) {
    case FieldKind::float64: {
      double v;
      std::memcpy(&v, p, sizeof v);
      return v;
    }
    case FieldKind::int64: {
      std::int64_t v;
      std::memcpy(&v, p, sizeof v);
      return v;
    }
    case FieldKind::boolean:
      return std::to_integer<std::uint8_t>(*p) != 0;
    case FieldKind::symbol: {
      std::int32_t v;
      std::memcpy(&v, p, sizeof v);
      return Symbol{v};
    }
    case FieldKind::cell: {
      std::int64_t v;
      std::memcpy(&v, p, sizeof v);
      return CellRef{column.type().cell_dim(), v};
    }
    case FieldKind::vector: {
      std::vector<double> v(static_cast<std::size_t>(column.type().width()));
      std::memcpy(v.data(), p, column.type().row_size());
      return v;
    }
  }
  return 0.0;
}

void Values::check_storable(const std::string& field, const Value& value) const {
  if (const auto* s = std::get_if<Symbol>(&value))
    TC_REQUIRE(s->id >= 0 && static_cast<std::size_t>(s->id) < symbols_.size(), IndexError,
               "field '" << field << "': symbol id " << s->id << " is not in the symbol table");
  if (const auto* r = std::get_if<CellRef>(&value))
    TC_REQUIRE(
        r->id >= -1 && r->dim >= 0 && r->dim <= dimension_ &&
            (r->id == -1 || static_cast<std::size_t>(r->id) < tables_[r->dim].rows()),
        IndexError,
        "field '" << field << "': cell reference " << r->id << " is out of range for dimension " << r->dim);
}

void Values::write_value(Column& column, std::size_t row, const Value& value) {
  const FieldType type = column.type();
  TC_REQUIRE(type_of(value) == type, TypeError,
             "field '" << column.name() << "' has type " << type.name() << ", cannot store a "
                       << type_of(value).name() << " value");
  check_storable(column.name(), value);
  std::byte* p = column.row_bytes(row);
  switch (type.kind()) {
    case FieldKind::float64:
      std::memcpy(p, &std::get<double>(value), 8);
      break;
    case FieldKind::int64:
      std::memcpy(p, &std::get<std::int64_t>(value), 8);
      break;
    case FieldKind::boolean:
      *p = std::byte(std::get<bool>(value) ? 1 : 0);
      break;
    case FieldKind::symbol:
      std::memcpy(p, &std::get<Symbol>(value).id, 4);
      break;
    case FieldKind::cell:
      std::memcpy(p, &std::get<CellRef>(value).id, 8);
      break;
    case FieldKind::vector:
      std::memcpy(p, std::get<std::vector<double>>(value).data(), type.row_size());
      break;
  }
  column.set_present(row, true);
}

Record Values::record(int d, CellId c) const {
  check_cell(d, c, "Values::record");
  Record out;
  for (const auto& column : tables_[d].columns())
    if (column->present(static_cast<std::size_t>(c))) out.set(column->name(), read_value(*column, c));
  return out;
}

void Values::check_record(int d, const Record& r, const char* where) const {
  for (const auto& [name, value] : r) {
    const FieldType type = type_of(value);  // ValueError for a vector no field type holds
    if (const Column* column = tables_[d].find(name))
      TC_REQUIRE(column->type() == type, TypeError,
                 where << ": field '" << name << "' of dimension " << d << " has type "
                       << column->type().name() << ", cannot store a " << type.name() << " value");
    check_storable(name, value);
  }
}

void Values::write_record(int d, CellId c, const Record& r) {
  for (const auto& [name, value] : r) {
    Column* column = tables_[d].find(name);
    if (!column) column = &tables_[d].add(name, type_of(value), false);
    write_value(*column, static_cast<std::size_t>(c), value);
  }
}

void Values::fuse(int d, CellId c, const Record& r) {
  check_cell(d, c, "Values::fuse");
  // Every type and value is checked before anything is written (a symbol or a cell
  // reference out of range too), so that a bad record changes nothing.
  check_record(d, r, "Values::fuse");
  write_record(d, c, r);
}

void Values::replace(int d, CellId c, const Record& r) {
  check_cell(d, c, "Values::replace");
  // Checked before the cell's fields are cleared: a bad record leaves its value as it was.
  check_record(d, r, "Values::replace");
  for (const auto& column : tables_[d].columns()) column->set_present(static_cast<std::size_t>(c), false);
  write_record(d, c, r);
}

void Values::set(int d, CellId c, std::string_view field, const Value& value) {
  check_cell(d, c, "Values::set");
  write_value(tables_[d].get(field), static_cast<std::size_t>(c), value);
}

Value Values::get(int d, CellId c, std::string_view field) const {
  check_cell(d, c, "Values::get");
  const Column& column = tables_[d].get(field);
  TC_REQUIRE(column.present(static_cast<std::size_t>(c)), KeyError,
             "field '" << field << "' is absent on cell " << c << " of dimension " << d);
  return read_value(column, static_cast<std::size_t>(c));
}

bool Values::is_a(int d, CellId c, const RecordType& type) const {
  check_cell(d, c, "Values::is_a");
  for (const auto& [field, field_type] : type.fields) {
    const Column* column = tables_[d].find(field);
    if (!column || !(column->type() == field_type) || !column->present(static_cast<std::size_t>(c)))
      return false;
  }
  return true;
}

bool Values::is_a(int d, CellId c, std::string_view type_name) const {
  return is_a(d, c, record_types_.get(type_name));
}

void Values::set_policy(int d, const std::string& field, FieldPolicy policy) {
  const Column& column = table(d).get(field);
  const FieldKind k = column.type().kind();
  const bool real = k == FieldKind::float64 || k == FieldKind::vector;
  const bool ordered = real || k == FieldKind::int64 || k == FieldKind::boolean;
  switch (policy.merge) {
    case MergeRule::average:
      TC_REQUIRE(
          real, ValueError,
          "merge rule 'average' needs a float64 or vec field, '" << field << "' is " << column.type().name());
      break;
    case MergeRule::sum:
      TC_REQUIRE(real || k == FieldKind::int64, ValueError,
                 "merge rule 'sum' needs a numeric field, '" << field << "' is " << column.type().name());
      break;
    case MergeRule::min:
    case MergeRule::max:
      TC_REQUIRE(ordered, ValueError,
                 "merge rules 'min'/'max' need a numeric or bool field, '" << field << "' is "
                                                                           << column.type().name());
      break;
    case MergeRule::keep:
      break;
  }
  TC_REQUIRE(
      policy.split != SplitRule::divide || real, ValueError,
      "split rule 'divide' needs a float64 or vec field, '" << field << "' is " << column.type().name());
  policies_[d][field] = policy;
}

FieldPolicy Values::policy(int d, const Column& column) const {
  auto it = policies_[d].find(column.name());
  return it != policies_[d].end() ? it->second : default_policy(column.type());
}

void Values::add_merge_hook(int d, MergeHook hook) {
  merge_hooks_[table(d).dim()].push_back(std::move(hook));
}
void Values::add_split_hook(int d, SplitHook hook) {
  split_hooks_[table(d).dim()].push_back(std::move(hook));
}

Values Values::clone() const {
  Values copy(dimension_);
  for (int d = 0; d <= max_dimension; ++d) copy.tables_[d] = tables_[d].clone();
  copy.symbols_ = symbols_;
  copy.record_types_ = record_types_;
  copy.policies_ = policies_;
  copy.merge_hooks_ = merge_hooks_;
  copy.split_hooks_ = split_hooks_;
  return copy;
}

}  // namespace topocoll
