#pragma once
#include <array>
#include <cstdint>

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

/// A cell named by its dimension and its id.
struct Cell {
  int dim = 0;
  CellId id = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

}  // namespace topocoll
