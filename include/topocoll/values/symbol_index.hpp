#pragma once
// For a symbol column: the cells holding each symbol. Transformations anchor
// patterns like 'token here instead of scanning every cell, so a step costs O(1)
// in the size of the complex. Kept up to date by the writes of transformations;
// rebuilt (O(cells)) after any other write access to the column.
#include <cstdint>
#include <span>
#include <vector>

#include "topocoll/core/types.hpp"

namespace topocoll {

class SymbolIndex {
 public:
  /// From the column's values and presence (present[i] == 0: cell i is not indexed).
  void build(std::span<const std::int32_t> values, std::span<const std::uint8_t> present);
  /// The cells that hold symbol `id` (in no particular order).
  std::span<const Index> cells(std::int32_t id) const;
  std::size_t count(std::int32_t id) const { return cells(id).size(); }
  /// Cell `cell` now holds `to` (-1: absent) instead of what it held.
  void move(Index cell, std::int32_t to);

 private:
  std::vector<std::vector<Index>> lists_;
  std::vector<std::int64_t> slot_;  // position of each cell in its list, -1 if none
  std::vector<std::int32_t> held_;  // the symbol each indexed cell holds, -1 if none
};

}  // namespace topocoll
