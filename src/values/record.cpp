#include "topocoll/values/record.hpp"

#include <algorithm>

#include "core/check.hpp"
#include "topocoll/values/field_table.hpp"

namespace topocoll {

FieldType type_of(const Value& value) {
  struct Visitor {
    FieldType operator()(double) const { return FieldType::float64(); }
    FieldType operator()(std::int64_t) const { return FieldType::int64(); }
    FieldType operator()(bool) const { return FieldType::boolean(); }
    FieldType operator()(Symbol) const { return FieldType::symbol(); }
    FieldType operator()(const CellRef& r) const { return FieldType::cell(r.dim); }
    FieldType operator()(const std::vector<double>& v) const {
      return FieldType::vector(static_cast<int>(v.size()));
    }
  };
  return std::visit(Visitor{}, value);
}

Record::Record(std::initializer_list<Entry> entries) {
  for (const auto& [name, value] : entries) set(name, value);
}

Record& Record::set(std::string name, Value value) {
  for (auto& [n, v] : entries_) {
    if (n == name) {
      v = std::move(value);
      return *this;
    }
  }
  check_identifier(name, "field");
  entries_.emplace_back(std::move(name), std::move(value));
  return *this;
}

const Value* Record::find(std::string_view name) const {
  for (const auto& [n, v] : entries_)
    if (n == name) return &v;
  return nullptr;
}

const Value& Record::at(std::string_view name) const {
  const Value* v = find(name);
  TC_REQUIRE(v, KeyError, "record has no field '" << name << "'");
  return *v;
}

bool Record::erase(std::string_view name) {
  auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.first == name; });
  if (it == entries_.end()) return false;
  entries_.erase(it);
  return true;
}

Record operator+(Record left, const Record& right) {
  for (const auto& [name, value] : right) left.set(name, value);
  return left;
}

bool operator==(const Record& a, const Record& b) {
  if (a.size() != b.size()) return false;
  for (const auto& [name, value] : a) {
    const Value* other = b.find(name);
    if (!other || !(*other == value)) return false;
  }
  return true;
}

bool RecordType::matches(const Record& record) const {
  for (const auto& [field, type] : fields) {
    const Value* v = record.find(field);
    if (!v || !(type_of(*v) == type)) return false;
  }
  return true;
}

const RecordType& RecordTypes::declare(RecordType type) {
  check_identifier(type.name, "record type");
  for (const auto& [field, t] : type.fields) check_identifier(field, "field");
  for (std::size_t i = 0; i < type.fields.size(); ++i)
    for (std::size_t j = i + 1; j < type.fields.size(); ++j)
      TC_REQUIRE(type.fields[i].first != type.fields[j].first, ValueError,
                 "record " << type.name << ": field '" << type.fields[i].first << "' is declared twice");
  if (const RecordType* existing = find(type.name)) {
    TC_REQUIRE(existing->fields == type.fields, ValueError,
               "record " << type.name << " is already declared with other fields");
    return *existing;
  }
  types_.push_back(std::move(type));
  return types_.back();
}

const RecordType* RecordTypes::find(std::string_view name) const {
  for (const auto& t : types_)
    if (t.name == name) return &t;
  return nullptr;
}

const RecordType& RecordTypes::get(std::string_view name) const {
  const RecordType* t = find(name);
  TC_REQUIRE(t, KeyError, "no record type '" << name << "' is declared");
  return *t;
}

}  // namespace topocoll
