#pragma once
// The seed paper's path transformations and classic workloads, written in the IR:
// ready to run, and the reference for writing one's own. Each names the fields it
// reads and writes; "embedding" is the number of coordinates (2 or 3: px, py[, pz]).
#include <string>

#include "topocoll/rewrite/transformation.hpp"

namespace topocoll {
class Values;
}

namespace topocoll::models {

using rewrite::Transformation;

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

}  // namespace topocoll::models
