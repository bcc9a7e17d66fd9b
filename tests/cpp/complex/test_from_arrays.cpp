#include <array>
#include <cmath>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/core/error.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {
// The regular icosahedron: 12 vertices, 20 triangles.
void icosahedron(std::vector<double>& p, std::vector<CellId>& t) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  p = {-1, g,  0,  1, g, 0,  -1, -g, 0,  1, -g, 0, 0,  -1, g,  0,  1, g,
       0,  -1, -g, 0, 1, -g, g,  0,  -1, g, 0,  1, -g, 0,  -1, -g, 0, 1};
  t = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,  11, 10, 2,  10, 7, 6, 7, 1, 8,
       3, 9,  4, 3, 4, 2, 3, 2, 6, 3, 6, 8,  3, 8,  9,  4, 9, 5, 2, 4,  11, 6,  2,  10, 8,  6, 7, 9, 8, 1};
}
}  // namespace

TEST_CASE("from_arrays: an icosahedron of triangles is a sphere") {
  std::vector<double> p;
  std::vector<CellId> t;
  icosahedron(p, t);
  Complex c = from_arrays(p, 3, t, CellShape::triangle);
  require_valid(c, {12, 30, 20, 0});
  REQUIRE(c.betti() == std::vector<CellId>{1, 0, 1});
  REQUIRE(c.euler_characteristic() == 2);
  REQUIRE(c.boundary(1).empty());
}

TEST_CASE("from_arrays: inconsistently oriented triangles are reoriented") {
  std::vector<double> p;
  std::vector<CellId> t;
  icosahedron(p, t);
  for (std::size_t k = 0; k < t.size(); k += 6) std::swap(t[k + 1], t[k + 2]);  // flip every other one
  Complex c = from_arrays(p, 3, t, CellShape::triangle);
  require_valid(c, {12, 30, 20, 0});
  REQUIRE(c.betti() == std::vector<CellId>{1, 0, 1});
}

TEST_CASE("from_arrays: the surface of a cube from quads, a torus from a wrapped grid") {
  const std::vector<double> p{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  const std::vector<CellId> q{0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  Complex cube = from_arrays(p, 3, q, CellShape::quad);
  require_valid(cube, {8, 12, 6, 0});
  REQUIRE(cube.betti() == std::vector<CellId>{1, 0, 1});

  const CellId n = 4, m = 5;
  std::vector<double> tp;
  std::vector<CellId> tq;
  for (CellId i = 0; i < n; ++i)
    for (CellId j = 0; j < m; ++j) {
      const double u = 2 * M_PI * double(i) / double(n), v = 2 * M_PI * double(j) / double(m);
      tp.insert(tp.end(), {(3 + std::cos(v)) * std::cos(u), (3 + std::cos(v)) * std::sin(u), std::sin(v)});
      auto id = [&](CellId a, CellId b) { return ((a % n) * m + (b % m)); };
      tq.insert(tq.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  Complex torus = from_arrays(tp, 3, tq, CellShape::quad);
  require_valid(torus, {n * m, 2 * n * m, n * m, 0});
  REQUIRE(torus.betti() == std::vector<CellId>{1, 2, 1});
}

TEST_CASE("from_arrays: a block of hexahedra and a hollow one") {
  // A k x k x k block of unit cubes in VTK order; `hole` removes the centre cube.
  auto block = [](CellId k, bool hole) {
    std::vector<double> p;
    auto vid = [&](CellId x, CellId y, CellId z) { return (x * (k + 1) + y) * (k + 1) + z; };
    for (CellId x = 0; x <= k; ++x)
      for (CellId y = 0; y <= k; ++y)
        for (CellId z = 0; z <= k; ++z) p.insert(p.end(), {double(x), double(y), double(z)});
    std::vector<CellId> h;
    for (CellId x = 0; x < k; ++x)
      for (CellId y = 0; y < k; ++y)
        for (CellId z = 0; z < k; ++z) {
          if (hole && x == k / 2 && y == k / 2 && z == k / 2) continue;
          h.insert(h.end(),
                   {vid(x, y, z), vid(x + 1, y, z), vid(x + 1, y + 1, z), vid(x, y + 1, z), vid(x, y, z + 1),
                    vid(x + 1, y, z + 1), vid(x + 1, y + 1, z + 1), vid(x, y + 1, z + 1)});
        }
    return from_arrays(p, 3, h, CellShape::hexahedron);
  };
  Complex solid = block(2, false);
  require_valid(solid, {27, 54, 36, 8});
  REQUIRE(solid.betti() == std::vector<CellId>{1, 0, 0, 0});
  Complex hollow = block(3, true);
  require_valid(hollow, {64, 144, 108, 26});
  REQUIRE(hollow.betti() == std::vector<CellId>{1, 0, 1, 0});
}

TEST_CASE("from_arrays rejects what a combinatorial map cannot hold") {
  // Three triangles on one edge: non-manifold.
  const std::vector<double> p{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  CHECK_THROWS_AS(from_arrays(p, 3, std::vector<CellId>{0, 1, 2, 0, 1, 3, 0, 1, 4}, CellShape::triangle),
                  TopologyError);
  // A Mobius strip of quads: non-orientable.
  std::vector<double> mp;
  std::vector<CellId> mq;
  const CellId n = 6;
  for (CellId i = 0; i < n; ++i) {
    const double u = 2 * M_PI * double(i) / double(n);
    for (double s : {-0.3, 0.3})
      mp.insert(mp.end(), {(1 + s * std::cos(u / 2)) * std::cos(u), (1 + s * std::cos(u / 2)) * std::sin(u),
                           s * std::sin(u / 2)});
  }
  for (CellId i = 0; i < n; ++i) {
    const CellId a = 2 * i, b = 2 * i + 1;
    const CellId c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;  // the half twist
    mq.insert(mq.end(), {a, c, d, b});
  }
  CHECK_THROWS_AS(from_arrays(mp, 3, mq, CellShape::quad), TopologyError);
  CHECK_THROWS_WITH(from_arrays(mp, 3, mq, CellShape::quad), Catch::Contains("orientable"));
  // Bad ids and sizes.
  CHECK_THROWS_AS(from_arrays(p, 3, std::vector<CellId>{0, 1, 7}, CellShape::triangle), IndexError);
  CHECK_THROWS_AS(from_arrays(p, 3, std::vector<CellId>{0, 1, 2, 3}, CellShape::triangle), ValueError);
  CHECK_THROWS_AS(from_arrays(p, 4, std::vector<CellId>{0, 1, 2}, CellShape::triangle), ValueError);
  CHECK_THROWS_AS(from_arrays(p, 3, std::vector<CellId>{0, 1, 1}, CellShape::triangle), ValueError);
  const std::vector<double> bad{0, 0, 0, 1, 0, 0, 0, std::nan(""), 0};
  CHECK_THROWS_AS(from_arrays(bad, 3, std::vector<CellId>{0, 1, 2}, CellShape::triangle), ValueError);
}

TEST_CASE("from_arrays refuses cells that meet only at a vertex, which a map cannot hold") {
  // Each would be one vertex attribute over two vertex orbits: CGAL's is_valid() failed.
  const std::vector<double> p{0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0};
  const std::vector<CellId> bowtie{0, 1, 2, 0, 3, 4};
  CHECK_THROWS_WITH(from_arrays(p, 3, bowtie, CellShape::triangle),
                    Catch::Contains("vertex 0 is where 2 separate groups of 2-cells meet"));
  // A quad and a triangle closed around vertex 2 (fine), a third triangle on vertex 3 only.
  const std::vector<double> q{0, 0, 1, 0, 1, 1, 0, 1, 2, 2, 3, 2};
  const std::vector<std::int64_t> offsets{0, 4, 7, 10};
  const std::vector<CellId> polygons{0, 1, 2, 3, 1, 2, 3, 3, 4, 5};
  CHECK_THROWS_AS(from_polygons(q, 2, offsets, polygons), TopologyError);
  std::vector<double> cubes;
  for (int k = 0; k < 2; ++k)
    for (const auto& [x, y, z] : std::vector<std::array<double, 3>>{
             {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}})
      for (double c : {x + k, y + k, z + k}) cubes.push_back(c);
  cubes.resize(15 * 3);  // the second cube's vertex 0 is the first cube's vertex 6
  const std::vector<CellId> corner{0, 1, 2, 3, 4, 5, 6, 7, 6, 8, 9, 10, 11, 12, 13, 14};
  CHECK_THROWS_WITH(from_arrays(cubes, 3, corner, CellShape::hexahedron),
                    Catch::Contains("vertex 6 is where 2 separate groups of 3-cells meet"));
}

TEST_CASE("from_incidence orients a component by a 2-cell whose edge list has a direction") {
  // 2-cell 0 is a 2-gon (edges 1, 0 between vertices 0 and 1): its list reads the same
  // both ways round. 2-cell 1, a triangle on edge 1, must keep its stored cyclic order:
  // a saved complex whose lowest 2-cell is a 2-gon loaded with every 2-cell reversed.
  IncidenceData in;
  in.dimension = 2;
  in.vertices = 3;
  for (const std::vector<Index>& e : std::vector<std::vector<Index>>{{0, 1}, {0, 1}, {1, 2}, {0, 2}})
    in.faces[1].push_row(e);
  in.faces[2].push_row(std::vector<Index>{1, 0});
  in.faces[2].push_row(std::vector<Index>{1, 2, 3});
  const std::vector<double> xyz{0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Complex c = Complex::from_incidence(in, xyz, 3);
  require_valid(c, {3, 4, 2, 0});
  const auto triangle = c.faces(2, 1);
  REQUIRE(std::vector<CellId>(triangle.begin(), triangle.end()) == std::vector<CellId>{1, 2, 3});
}
