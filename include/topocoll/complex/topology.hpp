#pragma once
// Global topological invariants computed on a View (no map access, so they can
// run on any thread).
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll {

struct Components;

/// Connected components of the complex (of its 1-skeleton; dimension 0: every vertex alone).
/// Cost: O(vertices + edges), near-linear (a union-find).
Components connected_components(const View& view);

/// sum over d of (-1)^d count(d).
CellId euler_characteristic(const View& view);

/// Ranks over GF(2) of the boundary matrices: rank[d] = rank of d: C_d -> C_{d-1},
/// for d = 0..D+1 (rank[0] = rank[D+1] = 0). Ranks of d = 1 and d = D come from
/// union-find (exact, since a (D-1)-cell bounds at most two D-cells in a map);
/// the others from sparse column reduction. Cost: near-linear for those two; the
/// reductions are superlinear in the worst case (see rank_gf2).
std::vector<CellId> boundary_ranks(const View& view);

/// Betti numbers over GF(2): b_d = count(d) - rank[d] - rank[d+1]. Cost: boundary_ranks.
std::vector<CellId> betti_numbers(const View& view);

/// Rank over GF(2) of a sparse 0/1 matrix given by columns (entries listed with
/// multiplicity; even multiplicities cancel). `rows` is the number of rows.
/// Cost: O(n^2 m) in the worst case for n columns and m rows (every column reduced
/// by every earlier one, with fill-in); on the boundary matrices of meshes the
/// columns stay short and it is close to linear.
CellId rank_gf2(const Csr& columns, std::size_t rows);

/// The d-cells on the boundary of the complex (see Complex::boundary), sorted.
/// Cost: O(cells of dimensions d..D).
std::vector<CellId> boundary_cells(const View& view, int d);

}  // namespace topocoll
