#pragma once
// The handles Complex::handle gave out, and the ids their cells have now. Only cells
// someone took a handle on are listed, so a complex nobody names this way pays
// nothing, and an edit pays a lookup per id it changed.
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <unordered_map>
#include <utility>

#include "topocoll/core/types.hpp"

namespace topocoll::detail {

class CellHandles {
 public:
  /// The key of cell (d, id), made on first use. Keys come from one counter for the
  /// whole process: a handle of another complex (not a copy of this one) is found in
  /// none but its own.
  std::uint64_t key(int d, Index id);
  /// The cell's id now, or nothing once the cell is gone.
  std::optional<Index> find(int d, std::uint64_t key) const;
  /// Follows an edit of dimension d: `gone` cells drop their keys, `moves` carry them
  /// to their new ids. Cost: O(gone + moves) lookups.
  void follow(int d, std::span<const Index> gone, std::span<const std::pair<Index, Index>> moves);
  std::unique_ptr<CellHandles> clone() const;

 private:
  struct Table {
    std::unordered_map<Index, std::uint64_t> key_of;
    std::unordered_map<std::uint64_t, Index> id_of;
  };
  std::array<Table, max_dimension + 1> tables_;
  // Readers take handles concurrently (handle() is const on Complex); edits are
  // exclusive anyway.
  mutable std::mutex mutex_;
};

}  // namespace topocoll::detail
