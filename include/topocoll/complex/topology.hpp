#pragma once
// Global topological invariants computed on a View (no map access, so they can
// run on any thread).
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll {

struct Components;

/// Connected components of the complex (of its 1-skeleton; dimension 0: every vertex alone).
Components connected_components(const View& view);

/// sum over d of (-1)^d count(d).
CellId euler_characteristic(const View& view);

/// Ranks over GF(2) of the boundary matrices: rank[d] = rank of d: C_d -> C_{d-1},
/// for d = 0..D+1 (rank[0] = rank[D+1] = 0). Ranks of d = 1 and d = D come from
/// union-find (exact, since a (D-1)-cell bounds at most two D-cells in a map);
/// the others from sparse column reduction.
std::vector<CellId> boundary_ranks(const View& view);

/// Betti numbers over GF(2): b_d = count(d) - rank[d] - rank[d+1].
std::vector<CellId> betti_numbers(const View& view);

/// Rank over GF(2) of a sparse 0/1 matrix given by columns (entries listed with
/// multiplicity; even multiplicities cancel). `rows` is the number of rows.
CellId rank_gf2(const Csr& columns, std::size_t rows);

/// The d-cells on the boundary of the complex (see Complex::boundary), sorted.
std::vector<CellId> boundary_cells(const View& view, int d);

}  // namespace topocoll
