#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/topology.hpp"

using namespace topocoll;

TEST_CASE("Betti numbers of the builders") {
  REQUIRE(sheet(20, 2).betti() == std::vector<CellId>{1, 0, 0, 0});
  REQUIRE(sheet(1, 1).betti() == std::vector<CellId>{1, 0, 0, 0});
  REQUIRE(closed_ring_of_cubes(20, 2).betti() == std::vector<CellId>{1, 1, 0, 0});
  REQUIRE(closed_ring_of_cubes(3, 1).betti() == std::vector<CellId>{1, 1, 0, 0});
  REQUIRE(ring(12).betti() == std::vector<CellId>{1, 1, 0});
  REQUIRE(grid(4, 3).betti() == std::vector<CellId>{1, 0, 0});
  REQUIRE(line(7).betti() == std::vector<CellId>{1, 0});
}

TEST_CASE("Euler characteristic is the alternating sum of the Betti numbers") {
  for (const Complex& c : {sheet(5, 3), closed_ring_of_cubes(6, 2), ring(9), grid(3, 3), line(4)}) {
    const auto b = c.betti();
    CellId alternating = 0;
    for (std::size_t d = 0; d < b.size(); ++d) alternating += (d % 2 ? -1 : 1) * b[d];
    REQUIRE(c.euler_characteristic() == alternating);
  }
  REQUIRE(sheet(20, 2).euler_characteristic() == 1);
  REQUIRE(closed_ring_of_cubes(20, 2).euler_characteristic() == 0);
}

TEST_CASE("the union-find ranks agree with column reduction") {
  for (const Complex& c : {sheet(4, 3), closed_ring_of_cubes(5, 2), ring(7), grid(3, 2)}) {
    auto view = c.view();
    const auto ranks = boundary_ranks(*view);
    for (int d = 1; d <= c.dimension(); ++d) {
      INFO("dimension " << d);
      REQUIRE(ranks[static_cast<std::size_t>(d)] ==
              rank_gf2(view->faces(d), static_cast<std::size_t>(view->count(d - 1))));
    }
  }
}

TEST_CASE("rank over GF(2) of small matrices") {
  Csr m;
  m.push_row(std::vector<Index>{0, 1});
  m.push_row(std::vector<Index>{1, 2});
  m.push_row(std::vector<Index>{0, 2});  // the sum of the first two
  REQUIRE(rank_gf2(m, 3) == 2);
  Csr doubled;
  doubled.push_row(std::vector<Index>{0, 0});  // cancels over GF(2)
  doubled.push_row(std::vector<Index>{1});
  REQUIRE(rank_gf2(doubled, 2) == 1);
}

TEST_CASE("connected components") {
  Complex s = sheet(3, 2);
  const Components one = s.components();
  REQUIRE(one.count == 1);
  REQUIRE(one.vertex_label == std::vector<Index>(static_cast<std::size_t>(s.count(0)), 0));
  // Two triangles that share nothing.
  const std::vector<double> p{0, 0, 1, 0, 0, 1, 5, 5, 6, 5, 5, 6};
  Complex two = from_arrays(p, 2, std::vector<CellId>{0, 1, 2, 3, 4, 5}, CellShape::triangle);
  const Components c = two.components();
  REQUIRE(c.count == 2);
  REQUIRE(c.vertex_label == std::vector<Index>{0, 0, 0, 1, 1, 1});
  REQUIRE(two.betti() == std::vector<CellId>{2, 0, 0});
}
