#include "topocoll/values/field_table.hpp"

#include <algorithm>
#include <cctype>

#include "core/check.hpp"

namespace topocoll {

void check_identifier(std::string_view name, const char* what) {
  bool ok = !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_');
  for (char ch : name) ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
  TC_REQUIRE(ok, ValueError, what << " name '" << name << "' is not an identifier ([A-Za-z_][A-Za-z0-9_]*)");
}

namespace {
std::string list_names(const std::vector<std::unique_ptr<Column>>& columns) {
  if (columns.empty()) return "none";
  std::string out;
  for (const auto& c : columns) out += (out.empty() ? "" : ", ") + c->name();
  return out;
}
}  // namespace

Column& FieldTable::add(const std::string& name, FieldType type, bool present) {
  check_identifier(name, "field");
  if (Column* existing = find(name)) {
    TC_REQUIRE(existing->type() == type, ValueError,
               "field '" << name << "' of dimension " << dim_ << " exists with type "
                         << existing->type().name() << ", cannot add it again as " << type.name());
    return *existing;
  }
  columns_.push_back(std::make_unique<Column>(name, type, rows_, present));
  return *columns_.back();
}

Column* FieldTable::find(std::string_view name) {
  for (auto& c : columns_)
    if (c->name() == name) return c.get();
  return nullptr;
}

const Column* FieldTable::find(std::string_view name) const {
  for (const auto& c : columns_)
    if (c->name() == name) return c.get();
  return nullptr;
}

Column& FieldTable::get(std::string_view name) {
  Column* c = find(name);
  TC_REQUIRE(
      c, KeyError,
      "no field '" << name << "' on dimension " << dim_ << " (fields: " << list_names(columns_) << ")");
  return *c;
}

const Column& FieldTable::get(std::string_view name) const {
  return const_cast<FieldTable*>(this)->get(name);
}

Column& FieldTable::get(std::string_view name, FieldType expected) {
  Column& c = get(name);
  TC_REQUIRE(c.type() == expected, TypeError,
             "field '" << name << "' of dimension " << dim_ << " has type " << c.type().name() << ", not "
                       << expected.name());
  return c;
}

const Column& FieldTable::get(std::string_view name, FieldType expected) const {
  return const_cast<FieldTable*>(this)->get(name, expected);
}

void FieldTable::remove(std::string_view name) {
  auto it = std::find_if(columns_.begin(), columns_.end(), [&](const auto& c) { return c->name() == name; });
  TC_REQUIRE(
      it != columns_.end(), KeyError,
      "no field '" << name << "' on dimension " << dim_ << " (fields: " << list_names(columns_) << ")");
  columns_.erase(it);
}

std::vector<std::string> FieldTable::names() const {
  std::vector<std::string> out;
  for (const auto& c : columns_) out.push_back(c->name());
  return out;
}

void FieldTable::resize(std::size_t rows) {
  for (auto& c : columns_) c->resize(rows);
  rows_ = rows;
}

void FieldTable::gather(std::span<const Index> source) {
  for (auto& c : columns_) c->gather(source);
  rows_ = source.size();
}

void FieldTable::copy_row(std::size_t from, std::size_t to) {
  for (auto& c : columns_) c->copy_row(from, to);
}

FieldTable FieldTable::clone() const {
  FieldTable copy(dim_, rows_);
  for (const auto& c : columns_) copy.columns_.push_back(c->clone());
  return copy;
}

}  // namespace topocoll
