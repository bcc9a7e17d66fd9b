#pragma once
// Subdivision schemes as transformations and patches (Loop, Catmull-Clark,
// Sierpinski) and `refine`, which applies their levels.
#include <string>
#include <vector>

#include "topocoll/rewrite/patch.hpp"
#include "topocoll/rewrite/transformation.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::models {

using rewrite::Patch;
using rewrite::Transformation;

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

/// Applies `levels` levels of a scheme (maximal-parallel, each patch once per level).
/// Throws ValueError, before changing anything, if the complex is not a 2-complex of
/// the scheme's cells (a closed one for Loop and Catmull-Clark) with positions.
void refine(Complex& complex, const Subdivision& scheme, int levels, int threads = 0);

}  // namespace topocoll::models
