#pragma once
// Patches on the topology itself: the paper's surgery, cell division, death and
// edge collapse, written in the IR.
#include <string>
#include <vector>

#include "topocoll/rewrite/patch.hpp"

namespace topocoll::models {

using rewrite::Patch;

/// The paper's surgery: two boundary (D-1)-cells (faces in 3D, edges in 2D) whose
/// vertices pair up closer than `epsilon` (the predicate P) are merged; merged cells
/// average their values (the default policy: the paper's average_0/1/2).
///   f1:[dim=D-1, on the boundary, vertices (~a1..~ak)], f2:[... (~b1..~bk)],
///   near(f1, f2, epsilon), P: |a_i - b_i| < epsilon for all i  =>  merge(f1, f2)
/// `corners`: 4 for the quads of a sheet of cubes, 2 for the edges of a 2D ring.
/// `ends`, when its field is named, keeps the surgery to the boundaries that are meant
/// to meet (see SurgeryEnds).
struct SurgeryEnds {
  std::string field;          ///< a symbol field of the (D-1)-cells ("": any boundary cells)
  std::string first, second;  ///< f1 carries `first` there, f2 `second` (absent: neither)
};
Patch surgery(int dimension, double epsilon, int corners = 0, const SurgeryEnds& ends = {});

/// Cell division of hexahedral 3-cells whose bool field `flag` is true: the cell is
/// cut in two by a new 2-cell through the midpoints of four parallel edges.
///   c:[dim=3, flag], f1..f4:[dim=2, f_k < c, vertices (u_k, w_k, w_k+1, u_k+1)],
///   e1..e4:[dim=1, faces (u_k, w_k)]  =>  split_edge(e_k, m_k = (u_k + w_k) / 2),
///   split_face(f_k, m_k, m_k+1), split_volume(c, (m1, m2, m3, m4))
/// The new vertices are the midpoints of their edges (px, py, pz; their other
/// fields stay absent until a rule writes them). Which of the three mid-planes is chosen follows
/// the scheduler's seeded choice among the overlapping matches of one cell.
Patch division(const std::string& flag = "divide");
/// Division of the quadrilateral 2-cells of a 2D tissue whose area (from px, py)
/// exceeds `min_area`, across their growth axis: the two opposite edges whose bool
/// field `axis` is true are cut at their midpoints and a new edge joins the midpoints.
///   c:[dim=2, edges (e1, ~e2, e3, ~e4), vertices (~u1..~u4)], e1.axis, e3.axis,
///   area(u1..u4) > min_area  =>  split_edge(e1, m1), split_edge(e3, m3),
///   split_face(c, m1, m3, s) with s.rest_length = (e2 + e4) / 2, s.axis = false
/// Each new vertex takes the mean of its edge's ends for every field of
/// `vertex_means`; the halves of a cut edge and the two daughters take their other
/// fields by the fields' split policies (SplitRule::divide halves a rest length or a
/// mass). In a row of squares (Odell's epithelium) the cut edges are the apical and
/// basal sides, which no other cell shares: the daughters and their neighbours stay quads.
Patch quad_division(double min_area, const std::string& axis = "grows", const std::string& rest_length = "L0",
                    const std::vector<std::string>& vertex_means = {"px", "py", "vx", "vy"});
/// Cell death: every d-cell whose bool field `flag` is true is removed; its faces
/// that no other cell needs go with it, its neighbours stay.
Patch death(int dimension, const std::string& flag = "dead");
/// Edge collapse: every edge whose bool field `flag` is true is contracted, its two
/// vertices merging into one (values averaged by the fields' policies).
Patch collapse(const std::string& flag = "collapse");

}  // namespace topocoll::models
