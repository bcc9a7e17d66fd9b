#include <catch2/catch.hpp>

#include <algorithm>

#include "topocoll/complex/builders.hpp"
#include "topocoll/view/csr.hpp"

using namespace topocoll;

TEST_CASE("transpose keeps multiplicity and sorts rows") {
  Csr a;
  a.push_row(std::vector<Index>{2, 0});
  a.push_row(std::vector<Index>{});
  a.push_row(std::vector<Index>{0, 0, 1});
  const Csr t = a.transpose(3);
  REQUIRE(t.rows() == 3);
  REQUIRE(std::vector<Index>(t.row(0).begin(), t.row(0).end()) == std::vector<Index>{0, 2, 2});
  REQUIRE(std::vector<Index>(t.row(1).begin(), t.row(1).end()) == std::vector<Index>{2});
  REQUIRE(std::vector<Index>(t.row(2).begin(), t.row(2).end()) == std::vector<Index>{0});
  REQUIRE(t.transpose(3).nnz() == a.nnz());
}

TEST_CASE("composition lists distinct targets, optionally without self") {
  // A path 0 - 1 - 2 as vertex -> edge and edge -> vertex relations.
  Csr up, down;
  up.push_row(std::vector<Index>{0});
  up.push_row(std::vector<Index>{0, 1});
  up.push_row(std::vector<Index>{1});
  down.push_row(std::vector<Index>{0, 1});
  down.push_row(std::vector<Index>{1, 2});
  const Csr n = compose_distinct(up, down, 3, true);
  REQUIRE(std::vector<Index>(n.row(1).begin(), n.row(1).end()) == std::vector<Index>{0, 2});
  const Csr with_self = compose_distinct(up, down, 3, false);
  REQUIRE(std::vector<Index>(with_self.row(0).begin(), with_self.row(0).end()) == std::vector<Index>{0, 1});
}

TEST_CASE("stencils: the interior of a grid lists its neighbours at fixed offsets") {
  topocoll::Complex g = topocoll::grid(20, 10);
  const topocoll::View& v = *g.view();
  const topocoll::Stencil& s = v.neighbor_stencil(2, 0);
  // Face (i, j) is i ny + j; an interior face's 8 neighbours are at these offsets.
  REQUIRE(s.deltas == std::vector<std::int64_t>{-11, -10, -9, -1, 1, 9, 10, 11});
  REQUIRE(s.regular_rows == 18 * 8);
  const topocoll::Csr& n = v.neighbors(2, 0);
  for (std::size_t f = 0; f < n.rows(); ++f) {
    const auto i = f / 10, j = f % 10;
    const bool interior = i > 0 && i < 19 && j > 0 && j < 9;
    REQUIRE(static_cast<bool>(s.regular[f]) == interior);
    if (interior)
      for (std::size_t k = 0; k < 8; ++k)
        REQUIRE(n.row(f)[k] == static_cast<topocoll::Index>(f) + s.deltas[k]);
  }
  // A relation with no common pattern has no stencil.
  topocoll::Csr irregular;
  for (int r = 0; r < 40; ++r) {
    std::vector<topocoll::Index> row;
    for (int k = 0; k <= r % 5; ++k) row.push_back(static_cast<topocoll::Index>((r * 7 + k * 3) % 40));
    std::sort(row.begin(), row.end());
    irregular.push_row(row);
  }
  REQUIRE(topocoll::find_stencil(irregular).deltas.empty());
}
