#include <cmath>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {
// Two unit cubes one unit apart along x: cube A's face x = 1 faces cube B's face x = 2.
Complex two_cubes() {
  std::vector<double> p;
  for (double x0 : {0.0, 2.0})
    for (auto [x, y, z] :
         {std::array{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}})
      p.insert(p.end(), {x0 + x, double(y), double(z)});
  std::vector<CellId> cells;
  for (CellId c = 0; c < 16; ++c) cells.push_back(c);
  return from_arrays(p, 3, cells, CellShape::hexahedron);
}

// The 2-cell of `c` whose vertices are exactly `vs`.
CellId face_with(const Complex& c, std::set<Index> vs) {
  for (CellId f = 0; f < c.count(2); ++f) {
    auto v = c.incident(2, f, 0);
    if (std::set<Index>(v.begin(), v.end()) == vs) return f;
  }
  FAIL("no such face");
  return -1;
}
}  // namespace

TEST_CASE("sewing two cubes merges the facing faces and their values") {
  Complex c = two_cubes();
  require_valid(c, {16, 24, 12, 2});
  // A's face x = 1 is vertices 1,2,5,6; B's face x = 2 is 8,11,12,15.
  const CellId fa = face_with(c, {1, 2, 5, 6}), fb = face_with(c, {8, 11, 12, 15});
  c.fields(0).add("tag", FieldType::int64());
  c.fields(0).add("mass", FieldType::float64());
  c.fields(0).add("partner", FieldType::cell(0));
  for (CellId v = 0; v < 16; ++v) {
    c.values().set(0, v, "tag", std::int64_t{v});
    c.values().set(0, v, "mass", 1.0 + double(v));
    c.values().set(0, v, "partner", CellRef{0, 15 - v});
  }
  c.values().set_policy(0, "mass", {MergeRule::sum, SplitRule::copy});
  int hook_calls = 0;
  c.values().add_merge_hook(0, [&](FieldTable&, Index, Index) { ++hook_calls; });

  c.sew(fa, fb, 1, 8);  // vertex 1 = (1,0,0) onto vertex 8 = (2,0,0)
  require_valid(c, {12, 20, 11, 2});
  REQUIRE(hook_calls == 4);
  REQUIRE(c.betti() == std::vector<CellId>{1, 0, 0, 0});
  // Merged-away ids are filled by the last cells: A keeps 0..7, B's 9 and 10 keep
  // theirs, 13 and 14 move into the freed 8 and 11.
  auto px = c.field(0, "px").values<double>();
  auto tag = c.field(0, "tag").values<std::int64_t>();
  auto mass = c.field(0, "mass").values<double>();
  auto partner = c.field(0, "partner").values<std::int64_t>();
  for (CellId v = 0; v < 8; ++v) REQUIRE(tag[static_cast<std::size_t>(v)] == v);
  for (CellId v = 8; v < 12; ++v)
    REQUIRE(tag[static_cast<std::size_t>(v)] ==
            std::vector<std::int64_t>{13, 9, 10, 14}[static_cast<std::size_t>(v - 8)]);
  // Merged vertices: positions averaged (default), mass summed (policy), tag kept.
  // The pairing is geometric: 1-8, 2-11, 5-12, 6-15 (y and z agree).
  auto py = c.field(0, "py").values<double>();
  auto pz = c.field(0, "pz").values<double>();
  for (std::size_t v : {1, 2, 5, 6}) {
    REQUIRE(px[v] == 1.5);
    REQUIRE(py[v] == (v == 2 || v == 6 ? 1.0 : 0.0));
    REQUIRE(pz[v] == (v >= 5 ? 1.0 : 0.0));
  }
  REQUIRE(mass[1] == 2.0 + 9.0);
  REQUIRE(mass[6] == 7.0 + 16.0);
  // Cell references follow the renumbering; one to a merged cell names its survivor.
  REQUIRE(partner[0] == 6);   // was 15, merged into 6
  REQUIRE(partner[1] == 11);  // was 14, moved into the freed 11
  REQUIRE(partner[6] == 9);   // was 9, kept
  // Edges and faces of the seam merged too: one 2-cell with two 3-cell sides.
  REQUIRE(c.boundary(2).size() == 10);
  REQUIRE(c.neighbors(3, 0, 2).size() == 1);
}

TEST_CASE("a failed sew leaves the complex unchanged") {
  Complex c = two_cubes();
  const CellId fa = face_with(c, {1, 2, 5, 6}), fb = face_with(c, {8, 11, 12, 15});
  CHECK_THROWS_AS(c.sew(fa, fb, 0, 8), ValueError);     // vertex 0 is not on fa
  CHECK_THROWS_AS(c.sew(fa, fa, 1, 1), TopologyError);  // onto itself
  CHECK_THROWS_AS(c.sew(fa, 99, 1, 8), IndexError);
  CHECK_THROWS_AS(c.sew(fa, fb, 1, 99), IndexError);
  require_valid(c, {16, 24, 12, 2});
  REQUIRE(c.topology_version() == 0);
  c.sew(fa, fb, 1, 8);
  require_valid(c, {12, 20, 11, 2});
  // The seam is interior now: sewing it again is refused.
  const CellId seam = face_with(c, {1, 2, 5, 6});
  const CellId other = face_with(c, {0, 3, 4, 7});
  CHECK_THROWS_AS(c.sew(seam, other, 1, 0), TopologyError);
  require_valid(c, {12, 20, 11, 2});
}

TEST_CASE("sewing in a batch: the sheet closes into a tube") {
  Complex s = sheet(6, 2);
  // End faces x = 0 and x = 6: ids fyz(0, j) = j and fyz(6, j) = 6 * 9 + j.
  std::vector<SewPair> pairs;
  for (CellId j = 0; j < 2; ++j) pairs.push_back({j, 6 * 9 + j, 2 * j, (6 * 3 + j) * 2});
  s.sew(pairs);
  require_valid(s, {36, 78, 54, 12});
  REQUIRE(s.betti() == std::vector<CellId>{1, 1, 0, 0});
  // The volumes now form a ring: each end volume is a 2-neighbour of the other end.
  REQUIRE(s.neighbors(3, 0, 2).size() == 3);
}

TEST_CASE("2D: a row of squares closes into a ring, a twisted one is refused") {
  Complex row = grid(5, 1);
  // End edges x = 0 (edge 0: vertices 0-1) and x = 5 (edge 5 * 3: vertices 10-11).
  CHECK_THROWS_AS(row.sew(0, 15, 0, 11), TopologyError);  // a Mobius strip
  require_valid(row, {12, 16, 5, 0});
  row.sew(0, 15, 0, 10);
  require_valid(row, {10, 15, 5, 0});
  REQUIRE(row.betti() == std::vector<CellId>{1, 1, 0});
}

TEST_CASE("2D: separate pieces are turned over when the pairing needs it") {
  // Two unit squares with a gap between: the first counterclockwise, the second
  // clockwise. Separate components keep the orientation they are given.
  const std::vector<double> p{0, 0, 1, 0, 1, 1, 0, 1, 2, 0, 3, 0, 3, 1, 2, 1};
  Complex c = from_arrays(p, 2, std::vector<CellId>{0, 1, 2, 3, 4, 7, 6, 5}, CellShape::quad);
  auto edge_between = [&](Index u, Index v) {
    for (CellId e = 0; e < c.count(1); ++e) {
      auto f = c.faces(1, e);
      if ((f[0] == u && f[1] == v) || (f[0] == v && f[1] == u)) return e;
    }
    return CellId{-1};
  };
  // Gluing 1-2 to 4-7 as 1-4, 2-7 needs the second square turned over.
  c.sew(edge_between(1, 2), edge_between(4, 7), 1, 4);
  require_valid(c, {6, 7, 2, 0});
  auto px = c.field(0, "px").values<double>();
  auto py = c.field(0, "py").values<double>();
  REQUIRE(px[1] == 1.5);
  REQUIRE(py[1] == 0.0);
  REQUIRE(py[2] == 1.0);
}

TEST_CASE("1D: a sequence closes into a cycle") {
  Complex l = line(5);
  CHECK_THROWS_AS(l.sew(0, 2, 0, 2), TopologyError);  // vertex 2 is inside
  l.sew(0, 4, 0, 4);
  require_valid(l, {4, 4, 0, 0});
  REQUIRE(l.betti() == std::vector<CellId>{1, 1});
  REQUIRE(l.field(0, "px").values<double>()[0] == 2.0);
}
