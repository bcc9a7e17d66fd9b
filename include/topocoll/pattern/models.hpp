#pragma once
// The seed paper's transformations and classic workloads, written in the IR: ready
// to run, and the reference for writing one's own. Each names the fields it reads
// and writes; "embedding" is the number of coordinates (2 or 3: px, py[, pz]).
#include "topocoll/pattern/patch.hpp"
#include "topocoll/pattern/transformation.hpp"

namespace topocoll {
class Values;
}

namespace topocoll::pattern::models {

/// trans <3,2> token = { 'back, 'token, 'cell => 'cell, 'back, 'token ;
///                       'back, 'token => 'token, 'back }   (on the symbol field `value`)
/// For the 2-cells of a 2-complex: token(2, 1).
Transformation token(int n = 3, int p = 2);

/// record Vertex = { px, py, pz, vx, vy, vz, ax, ay, az, m : float } and
/// record Edge = { k, L0, mu, vL : float, vi, vj : cell } (without pz, vz, az in 2D).
void declare_mechanics_records(Values& values, int embedding = 3);

/// trans <0> init_0 = { v => v + { m = 1.0, vx = 0.0, ..., az = 0.0 } }: fusion adds
/// the fields the mechanics needs to every vertex, keeping its position.
Transformation init_vertices(int embedding = 3);

/// trans <1> init_1 [k = 10, mu = 2] = { e => e + { vi, vj = the edge's vertices
/// (a facesfold, smaller id first), k, mu, L0 = the current length, vL = 0.0 } }.
Transformation init_edges(int embedding = 3);

/// The paper's update_spring over e:Edge: L = |pj - pi|, e_ij = (pj - pi)/L,
/// vL = (vj - vi) . e_ij, f = k (L0 - L) - mu vL; e + { vL, fx, fy[, fz] = f e_ij }.
Transformation update_spring(int embedding = 3);

/// The paper's integration [delta_t = 0.01] over vi:Vertex with the cofacesfold of
/// the spring forces, with the physical sign: an edge pushes its end vi by -f e_ij
/// and its end vj by +f e_ij (the listing has them the other way round, which pulls
/// a compressed spring further together). Then a = F/m, v += dt a_old, p += dt v_old.
Transformation integration(int embedding = 3);

/// Conway's Game of Life on the 2-cells of a 2-complex, with the 0-neighbourhood
/// (cells sharing a vertex: the Moore neighbourhood on a grid) and a neighborsfold
/// counting the living neighbours of the bool field `field`.
Transformation game_of_life(const std::string& field = "alive");

/// Explicit diffusion of the float field `field` on the n-cells through their
/// p-neighbours: u += rate * sum over neighbours (u_nb - u) [rate = 0.1]. The total
/// is conserved (up to rounding) where the neighbourhood is symmetric.
Transformation diffusion(int n, int p, const std::string& field = "u");

/// The paper's surgery: two boundary (D-1)-cells (faces in 3D, edges in 2D) whose
/// vertices pair up closer than `epsilon` (the predicate P) are merged; merged cells
/// average their values (the default policy: the paper's average_0/1/2).
///   f1:[dim=D-1, on the boundary, vertices (~a1..~ak)], f2:[... (~b1..~bk)],
///   near(f1, f2, epsilon), P: |a_i - b_i| < epsilon for all i  =>  merge(f1, f2)
/// `corners`: 4 for the quads of a sheet of cubes, 2 for the edges of a 2D ring.
Patch surgery(int dimension, double epsilon, int corners = 0);

/// A subdivision scheme as transformations and patches, one level being: the
/// `before` transformations (vertex rules computing the new positions of the old
/// vertices into qx, qy[, qz], on the old mesh), the `edges` patch (a new vertex in
/// every edge, by the scheme's stencil), the `faces` patch (every 2-cell cut into
/// its new cells), then the `after` transformations (old vertices moved to q).
/// New vertices carry edge_point = true until the next level.
struct Subdivision {
  std::string name;
  std::vector<Transformation> before;
  Patch edges, faces;
  std::vector<Transformation> after;
  std::vector<RecordType> records;  ///< declared on the complex first
  int face_size = 3;                ///< the 2-cells it takes: triangles (3) or quads (4)
  bool closed = true;               ///< needs every edge between two 2-cells
};

/// Loop subdivision of a closed triangle surface: edge points 3/8 (a + b) + 1/8 (c +
/// d), old vertices (1 - n beta) v + beta sum(neighbours), beta = (5/8 - (3/8 + cos(2
/// pi / n) / 4)^2) / n; every triangle into 4.
Subdivision loop_subdivision();
/// Catmull-Clark subdivision of a closed quad surface: face points (centroids),
/// edge points (a + b + f + g) / 4, old vertices (F + 2 R + (n - 3) v) / n; every quad
/// into 4 around its face point.
Subdivision catmull_clark();
/// The Sierpinski triangle: every triangle replaced by its three corner triangles
/// (the middle one removed), on positions px, py (embedding 2) or px, py, pz.
Subdivision sierpinski(int embedding = 2);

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

/// Applies `levels` levels of a scheme (maximal-parallel, each patch once per level).
/// Throws ValueError, before changing anything, if the complex is not a 2-complex of
/// the scheme's cells (a closed one for Loop and Catmull-Clark) with positions.
void refine(Complex& complex, const Subdivision& scheme, int levels, int threads = 0);

}  // namespace topocoll::pattern::models
