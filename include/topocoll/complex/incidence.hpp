#pragma once
// A complex described by its incidence alone: for each dimension d >= 1, the list
// of (d-1)-cells on the boundary of each d-cell. This is what builders produce,
// what the HDF5 format stores, and what Complex::from_incidence turns into a
// combinatorial map.
//
//  - faces[1]: the two vertices of each edge (a loop edge lists one vertex twice);
//  - faces[2]: the edges of each 2-cell in cyclic order (consecutive edges share a
//    vertex, the last meets the first); either turning direction;
//  - faces[3]: the 2-cells of each 3-cell; each 3-cell must be closed (every edge
//    of its 2-cells bounds exactly two of them).
// A combinatorial map holds pure, orientable quasi-manifolds: every cell lies on a
// top cell, a (D-1)-cell bounds at most two D-cells, and the D-cells can be oriented
// consistently. from_incidence orients them itself and reports anything else.
#include <array>

#include "topocoll/core/types.hpp"
#include "topocoll/view/csr.hpp"

namespace topocoll {

struct IncidenceData {
  int dimension = 0;
  CellId vertices = 0;
  std::array<Csr, max_dimension + 1> faces;  // faces[d] for d = 1..dimension

  CellId count(int d) const { return d == 0 ? vertices : static_cast<CellId>(faces[d].rows()); }
};

}  // namespace topocoll
