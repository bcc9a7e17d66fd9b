#include <catch2/catch.hpp>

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
