#include <algorithm>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"

using namespace topocoll;
using topocoll::testing::as_vector;

namespace {
std::set<Index> vertex_set(const Complex& c, int d, CellId cell) {
  auto v = c.incident(d, cell, 0);
  return {v.begin(), v.end()};
}
}  // namespace

TEST_CASE("a single cube: faces, cofaces and incidence") {
  Complex c = sheet(1, 1);
  REQUIRE(c.counts() == Counts{8, 12, 6, 1});
  // The cube's six faces, in increasing id order.
  REQUIRE(as_vector(c.faces(3, 0)) == std::vector<Index>{0, 1, 2, 3, 4, 5});
  for (CellId f = 0; f < 6; ++f) {
    REQUIRE(as_vector(c.cofaces(2, f)) == std::vector<Index>{0});
    // Edges in cyclic order: each shares a vertex with the next.
    auto edges = as_vector(c.faces(2, f));
    REQUIRE(edges.size() == 4);
    REQUIRE(edges[0] == *std::min_element(edges.begin(), edges.end()));
    for (std::size_t i = 0; i < 4; ++i) {
      auto a = c.faces(1, edges[i]), b = c.faces(1, edges[(i + 1) % 4]);
      const bool meet = a[0] == b[0] || a[0] == b[1] || a[1] == b[0] || a[1] == b[1];
      REQUIRE(meet);
    }
    REQUIRE(vertex_set(c, 2, f).size() == 4);
  }
  for (CellId e = 0; e < 12; ++e) {
    auto ends = c.faces(1, e);
    REQUIRE(ends[0] < ends[1]);
    REQUIRE(c.cofaces(1, e).size() == 2);
  }
  for (CellId v = 0; v < 8; ++v) {
    REQUIRE(c.cofaces(0, v).size() == 3);
    REQUIRE(c.incident(0, v, 2).size() == 3);
    REQUIRE(as_vector(c.incident(0, v, 3)) == std::vector<Index>{0});
  }
  REQUIRE(c.incident(3, 0, 0).size() == 8);
  REQUIRE(c.incident(3, 0, 1).size() == 12);
}

TEST_CASE("a single cube: p-neighbours as MGS defines them") {
  Complex c = sheet(1, 1);
  // Vertex 0 is (0,0,0); its 1-neighbours are the three vertices one edge away.
  REQUIRE(as_vector(c.neighbors(0, 0, 1)) == std::vector<Index>{1, 2, 4});
  for (CellId v = 0; v < 8; ++v) {
    REQUIRE(c.neighbors(0, v, 1).size() == 3);
    REQUIRE(c.neighbors(0, v, 2).size() == 6);  // all but the antipodal vertex
    REQUIRE(c.neighbors(0, v, 3).size() == 7);
  }
  for (CellId e = 0; e < 12; ++e) {
    REQUIRE(c.neighbors(1, e, 0).size() == 4);  // edges sharing a vertex
    REQUIRE(c.neighbors(1, e, 2).size() == 6);  // edges sharing a face
  }
  for (CellId f = 0; f < 6; ++f) {
    REQUIRE(c.neighbors(2, f, 1).size() == 4);  // faces sharing an edge
    REQUIRE(c.neighbors(2, f, 0).size() == 4);  // the opposite face shares no vertex
    REQUIRE(c.neighbors(2, f, 3).size() == 5);
  }
  REQUIRE(c.neighbors(3, 0, 2).empty());
}

TEST_CASE("volumes of the 20x2 sheet are 2-neighbours across faces") {
  Complex s = sheet(20, 2);
  auto id = [](CellId i, CellId j) { return static_cast<Index>(i * 2 + j); };
  REQUIRE(as_vector(s.neighbors(3, id(0, 0), 2)) == std::vector<Index>{id(0, 1), id(1, 0)});
  REQUIRE(as_vector(s.neighbors(3, id(7, 1), 2)) == std::vector<Index>{id(6, 1), id(7, 0), id(8, 1)});
  REQUIRE(as_vector(s.neighbors(3, id(19, 0), 2)) == std::vector<Index>{id(18, 0), id(19, 1)});
  // Through vertices, a middle volume touches all 3x2 - 1 volumes around it.
  REQUIRE(s.neighbors(3, id(7, 1), 0).size() == 5);
  // The geometry agrees: 2-neighbours share exactly 4 vertices.
  for (Index n : s.neighbors(3, id(7, 1), 2)) {
    auto a = vertex_set(s, 3, id(7, 1)), b = vertex_set(s, 3, n);
    std::vector<Index> common;
    std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
    REQUIRE(common.size() == 4);
  }
}

TEST_CASE("neighbours in a sequence and a ring of squares") {
  Complex l = line(5);
  REQUIRE(as_vector(l.neighbors(0, 0, 1)) == std::vector<Index>{1});
  REQUIRE(as_vector(l.neighbors(0, 2, 1)) == std::vector<Index>{1, 3});
  REQUIRE(as_vector(l.neighbors(1, 1, 0)) == std::vector<Index>{0, 2});
  Complex r = ring(6);
  for (CellId f = 0; f < 6; ++f) {
    std::vector<Index> expected{static_cast<Index>((f + 5) % 6), static_cast<Index>((f + 1) % 6)};
    std::sort(expected.begin(), expected.end());
    REQUIRE(as_vector(r.neighbors(2, f, 1)) == expected);
  }
}

TEST_CASE("boundary cells") {
  Complex c = sheet(1, 1);
  REQUIRE(c.boundary(2).size() == 6);
  REQUIRE(c.boundary(1).size() == 12);
  REQUIRE(c.boundary(0).size() == 8);
  REQUIRE(c.boundary(3).size() == 1);
  Complex tube = closed_ring_of_cubes(20, 2);
  // Apical and basal faces, and the two rims y = 0 and y = 2 a.
  REQUIRE(tube.boundary(2).size() == 2 * 20 * 2 + 2 * 20);
  REQUIRE(tube.boundary(3).size() == 40);
  REQUIRE(line(4).boundary(0) == std::vector<CellId>{0, 3});
  REQUIRE(ring(5).boundary(1).size() == 10);
}

TEST_CASE("queries reject bad ids and dimensions") {
  Complex s = sheet(2, 1);
  CHECK_THROWS_AS(s.faces(3, 2), IndexError);
  CHECK_THROWS_AS(s.faces(3, -1), IndexError);
  CHECK_THROWS_AS(s.faces(4, 0), IndexError);
  CHECK_THROWS_AS(s.faces(0, 0), ValueError);
  CHECK_THROWS_AS(s.cofaces(3, 0), ValueError);
  CHECK_THROWS_AS(s.neighbors(3, 0, 3), ValueError);
  CHECK_THROWS_AS(s.neighbors(1, 0, 4), ValueError);
  CHECK_THROWS_AS(s.incident(1, 0, 1), ValueError);
  CHECK_THROWS_AS(s.count(5), IndexError);
  CHECK_THROWS_WITH(s.faces(1, 1000), Catch::Contains("1-cell id 1000 is out of range"));
}
