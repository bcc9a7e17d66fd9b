#pragma once
// Compressed sparse rows: the flat form of every relation in a view
// (faces, cofaces, p-neighbours). Row i is indices[offsets[i] .. offsets[i+1]).
#include <cstdint>
#include <span>
#include <vector>

#include "topocoll/core/types.hpp"

namespace topocoll {

struct Csr {
  std::vector<std::int64_t> offsets{0};
  std::vector<Index> indices;

  std::size_t rows() const { return offsets.size() - 1; }
  std::size_t nnz() const { return indices.size(); }
  std::span<const Index> row(std::size_t i) const {
    return {indices.data() + offsets[i], static_cast<std::size_t>(offsets[i + 1] - offsets[i])};
  }
  std::size_t row_size(std::size_t i) const { return static_cast<std::size_t>(offsets[i + 1] - offsets[i]); }

  /// Appends a row (for incremental construction).
  void push_row(std::span<const Index> row);
  /// The transpose: row j lists the rows i whose row contains j, ascending,
  /// each once per occurrence. `columns` is the number of rows of the result.
  /// Cost: O(nnz + columns).
  Csr transpose(std::size_t columns) const;
  /// Memory held, in bytes.
  std::size_t bytes() const { return offsets.capacity() * 8 + indices.capacity() * sizeof(Index); }

  friend bool operator==(const Csr&, const Csr&) = default;
};

/// The rows of a relation of a set onto itself (neighbours) that list their cell's
/// neighbours at the same offsets: row i is {i + deltas[k]} where regular[i]. The
/// interior of a structured numbering (a grid's cells) is such a region; kernels
/// read its rows without the index array, with contiguous loads.
struct Stencil {
  std::vector<std::int64_t> deltas;   ///< ascending (empty: no stencil)
  std::vector<std::uint8_t> regular;  ///< per row
  std::size_t regular_rows = 0;
};

/// The most common row pattern of `relation` among a sample of its rows, if at
/// least half of the rows follow it. Cost: O(sample) to find the pattern, then
/// O(nnz) to mark the rows that follow it.
Stencil find_stencil(const Csr& relation);

/// Composition: row i of the result lists the distinct j reachable as a -> b
/// (sorted), optionally without i itself (for neighbourhoods of a relation onto
/// the same set). Cost: O(sum over rows i of the entries of b's rows reached from
/// i), with a sort per row.
Csr compose_distinct(const Csr& a, const Csr& b, std::size_t b_columns, bool exclude_self);

}  // namespace topocoll
