// The view after sewing, derived from the view before: equal to a fresh snapshot of
// the map in every relation, canonical orders and signs included.
#include <catch2/catch.hpp>

#include <cmath>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "view/identified.hpp"

using namespace topocoll;

namespace {

void require_same(const View& a, const View& b) {
  const int D = a.dimension();
  REQUIRE(b.dimension() == D);
  REQUIRE(a.counts() == b.counts());
  for (int d = 1; d <= D; ++d) {
    INFO("faces of dimension " << d);
    REQUIRE(a.faces(d) == b.faces(d));
  }
  for (int d = 0; d < D; ++d) {
    INFO("cofaces of dimension " << d);
    REQUIRE(a.cofaces(d) == b.cofaces(d));
  }
  REQUIRE(a.loops() == b.loops());
  const auto sa = a.top_orientation(), sb = b.top_orientation();
  REQUIRE(std::vector<std::int8_t>(sa.begin(), sa.end()) == std::vector<std::int8_t>(sb.begin(), sb.end()));
}

/// Sews `pairs`, derives the view from the one before and checks it against a
/// fresh snapshot; also that the complex's own view (derived or not) agrees.
void sew_and_check(Complex& c, std::span<const SewPair> pairs, bool derivable = true) {
  const std::shared_ptr<const View> before = c.view();
  const auto old_to_new = c.sew(pairs);
  const std::shared_ptr<const View> fresh = c.copy().view();
  const auto derived =
      detail::view_after_identification(*before, old_to_new.tables(), c.counts(), c.topology_version());
  if (derivable) {
    REQUIRE(derived);
    require_same(*derived, *fresh);
  }
  require_same(*c.view(), *fresh);
}

}  // namespace

TEST_CASE("identified view: the sheet of cubes closed into a tube in one batch") {
  for (CellId nx : {3, 6}) {
    Complex s = sheet(nx, 2);
    std::vector<SewPair> pairs;
    for (CellId j = 0; j < 2; ++j) pairs.push_back({j, nx * 9 + j, 2 * j, (nx * 3 + j) * 2});
    sew_and_check(s, pairs);
    REQUIRE(s.betti() == std::vector<CellId>{1, 1, 0, 0});
  }
}

TEST_CASE("identified view: one pair at a time, the second sharing an edge with the first") {
  Complex s = sheet(5, 2);
  const SewPair first{0, 5 * 9 + 0, 0, (5 * 3 + 0) * 2};
  s.view();
  const auto map = s.sew(std::span(&first, 1));
  require_same(*s.view(), *s.copy().view());
  // The second pair, renamed by the first sewing.
  const SewPair second{map(2, 1), map(2, 5 * 9 + 1), map(0, 2), map(0, (5 * 3 + 1) * 2)};
  sew_and_check(s, std::span(&second, 1));
  testing::require_valid(s, {30, 65, 45, 10});
  REQUIRE(s.betti() == std::vector<CellId>{1, 1, 0, 0});
}

TEST_CASE("identified view: 2D rings, and pieces turned over (snapshot)") {
  Complex row = grid(5, 1);
  const SewPair ring{0, 15, 0, 10};
  sew_and_check(row, std::span(&ring, 1));
  // Two separate squares whose pairing turns one over: the derivation gives way.
  const std::vector<double> p{0, 0, 1, 0, 1, 1, 0, 1, 2, 0, 3, 0, 3, 1, 2, 1};
  Complex c = from_arrays(p, 2, std::vector<CellId>{0, 1, 2, 3, 4, 7, 6, 5}, CellShape::quad);
  auto edge_between = [&](Index u, Index v) {
    for (CellId e = 0; e < c.count(1); ++e) {
      auto f = c.faces(1, e);
      if ((f[0] == u && f[1] == v) || (f[0] == v && f[1] == u)) return e;
    }
    return CellId{-1};
  };
  const SewPair turned{edge_between(1, 2), edge_between(4, 7), 1, 4};
  sew_and_check(c, std::span(&turned, 1), false);
}
