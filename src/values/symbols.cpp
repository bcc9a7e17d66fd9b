#include "topocoll/values/symbols.hpp"

#include "core/check.hpp"

namespace topocoll {

Symbol SymbolTable::intern(std::string_view name) {
  TC_REQUIRE(!name.empty(), ValueError, "SymbolTable::intern: a symbol name cannot be empty");
  auto [it, inserted] = ids_.try_emplace(std::string(name), static_cast<std::int32_t>(names_.size()));
  if (inserted) names_.emplace_back(name);
  return Symbol{it->second};
}

std::optional<Symbol> SymbolTable::find(std::string_view name) const {
  auto it = ids_.find(std::string(name));
  if (it == ids_.end()) return std::nullopt;
  return Symbol{it->second};
}

const std::string& SymbolTable::name(Symbol symbol) const {
  TC_REQUIRE(symbol.id >= 0 && static_cast<std::size_t>(symbol.id) < names_.size(), IndexError,
             "symbol id " << symbol.id << " is not in the symbol table (" << names_.size() << " symbols)");
  return names_[static_cast<std::size_t>(symbol.id)];
}

}  // namespace topocoll
