#pragma once
// Face-diagonal fibers: the two diagonals of every quadrilateral 2-cell (the inner
// fibers of Odell's 2D cells, the membrane fibers of Nagpal's cubes).
//
// They are springs of the mechanics, not cells of the complex: as extra 1-cells they
// would cut every square into triangles and change the complex (its 2-cells, its
// p-neighbourhoods, its Betti numbers). Derived from the 2-cells instead, they exist
// once per quad, need no storage, and follow the 2-cells through every topology
// change: merging two faces merges their diagonals. Fiber 2q + k of the q-th quad
// joins loop vertices (0, 2) for k = 0 and (1, 3) for k = 1.
#include <array>
#include <vector>

#include "topocoll/view/view.hpp"

namespace topocoll {

struct Fibers {
  std::vector<std::array<Index, 2>> ends;  // vertex ids of each fiber
  std::vector<Index> face;                 // the 2-cell that carries it
};

/// The diagonals of every quadrilateral 2-cell of the view, by increasing 2-cell id.
Fibers face_diagonals(const View& view);

}  // namespace topocoll
