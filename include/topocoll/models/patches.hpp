#pragma once
// Patches on the topology itself: the paper's surgery, cell division, death and
// edge collapse, written in the IR.
#include <string>

#include "topocoll/rewrite/patch.hpp"

namespace topocoll::models {

using rewrite::Patch;

/// The paper's surgery: two boundary (D-1)-cells (faces in 3D, edges in 2D) whose
/// vertices pair up closer than `epsilon` (the predicate P) are merged; merged cells
/// average their values (the default policy: the paper's average_0/1/2).
///   f1:[dim=D-1, on the boundary, vertices (~a1..~ak)], f2:[... (~b1..~bk)],
///   near(f1, f2, epsilon), P: |a_i - b_i| < epsilon for all i  =>  merge(f1, f2)
/// `corners`: 4 for the quads of a sheet of cubes, 2 for the edges of a 2D ring.
Patch surgery(int dimension, double epsilon, int corners = 0);

/// Cell division of hexahedral 3-cells whose bool field `flag` is true: the cell is
/// cut in two by a new 2-cell through the midpoints of four parallel edges.
///   c:[dim=3, flag], f1..f4:[dim=2, f_k < c, vertices (u_k, w_k, w_k+1, u_k+1)],
///   e1..e4:[dim=1, faces (u_k, w_k)]  =>  split_edge(e_k, m_k = (u_k + w_k) / 2),
///   split_face(f_k, m_k, m_k+1), split_volume(c, (m1, m2, m3, m4))
/// The new vertices are the midpoints of their edges (px, py, pz; their other
/// fields stay absent until a rule writes them). Which of the three mid-planes is chosen follows
/// the scheduler's seeded choice among the overlapping matches of one cell.
Patch division(const std::string& flag = "divide");
/// Cell death: every d-cell whose bool field `flag` is true is removed; its faces
/// that no other cell needs go with it, its neighbours stay.
Patch death(int dimension, const std::string& flag = "dead");
/// Edge collapse: every edge whose bool field `flag` is true is contracted, its two
/// vertices merging into one (values averaged by the fields' policies).
Patch collapse(const std::string& flag = "collapse");

}  // namespace topocoll::models
