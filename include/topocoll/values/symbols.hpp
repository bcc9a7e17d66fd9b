#pragma once
// Interned symbols (MGS's 'token, 'cell, 'back): a symbol field stores the id.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace topocoll {

struct Symbol {
  std::int32_t id = -1;
  friend bool operator==(const Symbol&, const Symbol&) = default;
};

class SymbolTable {
 public:
  /// The id of `name`, interning it on first use.
  Symbol intern(std::string_view name);
  /// The id of `name` if it was interned.
  std::optional<Symbol> find(std::string_view name) const;
  /// The name of a symbol; throws IndexError for an id that is not in the table.
  const std::string& name(Symbol symbol) const;
  std::size_t size() const { return names_.size(); }
  /// Names in id order.
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
  std::unordered_map<std::string, std::int32_t> ids_;
};

}  // namespace topocoll
