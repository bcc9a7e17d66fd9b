#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace topocoll {

/// A cell id at the API: dense per dimension (0..count(d)-1), valid until the next
/// topology change of the complex.
using CellId = std::int64_t;

/// A cell index inside flat views (CSR arrays, kernel arrays): 32 bits halve the
/// memory traffic of the kernels; a complex holds at most 2^31-1 cells per dimension.
using Index = std::int32_t;

/// The largest dimension of a complex.
inline constexpr int max_dimension = 3;

/// Cell counts per dimension, index d; zero above the dimension of the complex.
using Counts = std::array<CellId, max_dimension + 1>;

/// A map of ids per dimension d = 0..3 across a topology change: entry d has one
/// slot per d-cell of one numbering holding its id in the other (-1: no such cell;
/// cells merged into one share their survivor's id). Empty entries mean "unchanged".
using Renumbering = std::array<std::vector<Index>, max_dimension + 1>;

/// A cell named by its dimension and its id.
struct Cell {
  int dim = 0;
  CellId id = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

}  // namespace topocoll
