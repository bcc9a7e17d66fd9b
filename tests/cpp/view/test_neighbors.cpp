#include <catch2/catch.hpp>

#include <thread>

#include "topocoll/complex/builders.hpp"

using namespace topocoll;

TEST_CASE("a view is one snapshot per topology version") {
  Complex g = grid(3, 3);
  auto v1 = g.view();
  REQUIRE(g.view() == v1);
  REQUIRE(v1->topology_version() == 0);
  g.sew(0, 3 * 7, 0, 12);  // glue the first edge of x = 0 onto the first of x = 3
  auto v2 = g.view();
  REQUIRE(v2 != v1);
  REQUIRE(v2->topology_version() == 1);
  REQUIRE(v1->count(0) == 16);  // the old snapshot is untouched
  REQUIRE(v2->count(0) == 14);
}

TEST_CASE("neighbourhoods built concurrently are the same") {
  Complex s = sheet(30, 20);
  auto view = s.view();
  std::vector<const Csr*> got(4, nullptr);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] { got[static_cast<std::size_t>(t)] = &view->neighbors(3, 2); });
  for (auto& t : threads) t.join();
  for (int t = 1; t < 4; ++t) REQUIRE(got[static_cast<std::size_t>(t)] == got[0]);
  REQUIRE(got[0]->rows() == 600);
}

TEST_CASE("the loops of 2-cells follow their edges") {
  Complex s = sheet(2, 2);
  auto view = s.view();
  const Csr& loops = view->loops();
  const Csr& edges = view->faces(2);
  for (std::size_t f = 0; f < edges.rows(); ++f) {
    auto e = edges.row(f);
    auto v = loops.row(f);
    for (std::size_t i = 0; i < e.size(); ++i) {
      auto ends = view->faces(1).row(static_cast<std::size_t>(e[i]));
      const Index from = v[i], to = v[(i + 1) % v.size()];
      REQUIRE(((ends[0] == from && ends[1] == to) || (ends[0] == to && ends[1] == from)));
    }
  }
}
