#include "topocoll/values/symbol_index.hpp"

namespace topocoll {

void SymbolIndex::build(std::span<const std::int32_t> values, std::span<const std::uint8_t> present) {
  lists_.clear();
  slot_.assign(values.size(), -1);
  held_.assign(values.size(), -1);
  for (std::size_t i = 0; i < values.size(); ++i)
    if (present.empty() || present[i]) move(static_cast<Index>(i), values[i]);
}

std::span<const Index> SymbolIndex::cells(std::int32_t id) const {
  if (id < 0 || static_cast<std::size_t>(id) >= lists_.size()) return {};
  return lists_[static_cast<std::size_t>(id)];
}

void SymbolIndex::move(Index cell, std::int32_t to) {
  const auto c = static_cast<std::size_t>(cell);
  const std::int32_t from = held_[c];
  if (from == to) return;
  if (from >= 0) {
    // Swap-remove from the old list.
    auto& list = lists_[static_cast<std::size_t>(from)];
    const auto at = static_cast<std::size_t>(slot_[c]);
    list[at] = list.back();
    slot_[static_cast<std::size_t>(list[at])] = static_cast<std::int64_t>(at);
    list.pop_back();
  }
  held_[c] = to;
  slot_[c] = -1;
  if (to >= 0) {
    if (static_cast<std::size_t>(to) >= lists_.size()) lists_.resize(static_cast<std::size_t>(to) + 1);
    auto& list = lists_[static_cast<std::size_t>(to)];
    slot_[c] = static_cast<std::int64_t>(list.size());
    list.push_back(cell);
  }
}

}  // namespace topocoll
