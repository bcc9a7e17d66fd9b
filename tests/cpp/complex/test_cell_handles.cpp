// Complex::handle: names that follow cells through edits, and raise once the cell is
// gone, never naming the cell that moved into its id.
#include <catch2/catch.hpp>

#include <map>
#include <random>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/core/error.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {

/// Gives every d-cell an int64 field "tag" equal to its id and a handle on it.
std::vector<CellHandle> tag_and_handle(Complex& c, int d) {
  auto tags = c.fields(d).add("tag", FieldType::int64()).values<std::int64_t>();
  std::vector<CellHandle> out;
  for (CellId x = 0; x < c.count(d); ++x) {
    tags[static_cast<std::size_t>(x)] = x;
    out.push_back(c.handle(d, x));
  }
  return out;
}

std::int64_t tag(const Complex& c, int d, CellId id) {
  return c.field(d, "tag").values<const std::int64_t>()[static_cast<std::size_t>(id)];
}

/// Every handle names its own cell (the one that carries its tag) or raises, and
/// every live cell is named by the handle of its tag.
void require_handles_follow(const Complex& c, int d, const std::vector<CellHandle>& handles) {
  std::set<std::int64_t> live_tags;
  for (CellId x = 0; x < c.count(d); ++x) live_tags.insert(tag(c, d, x));
  REQUIRE(live_tags.size() == static_cast<std::size_t>(c.count(d)));
  for (std::size_t t = 0; t < handles.size(); ++t) {
    const bool live = live_tags.count(static_cast<std::int64_t>(t)) != 0;
    REQUIRE(c.alive(handles[t]) == live);
    if (live)
      REQUIRE(tag(c, d, c.id_of(handles[t])) == static_cast<std::int64_t>(t));
    else
      REQUIRE_THROWS_AS(c.id_of(handles[t]), IndexError);
  }
}

}  // namespace

TEST_CASE("handles: a removed volume's handle raises, the one moved into its id follows") {
  Complex c = sheet(4, 2);
  require_valid(c, {30, 59, 38, 8});
  const auto volumes = tag_and_handle(c, 3);
  const Renaming r = c.edit([](Editor& ed) { ed.remove(ed.cell(3, 2)); });
  // Its three boundary faces and the two edges only they held go with it.
  require_valid(c, {30, 57, 35, 7});
  REQUIRE(r(3, 7) == 2);
  REQUIRE_FALSE(c.alive(volumes[2]));
  REQUIRE_THROWS_WITH(c.id_of(volumes[2]),
                      Catch::Matchers::Contains("3-cell 2") && Catch::Matchers::Contains("removed the cell"));
  REQUIRE(c.id_of(volumes[7]) == 2);
  REQUIRE(tag(c, 3, c.id_of(volumes[7])) == 7);
  require_handles_follow(c, 3, volumes);
  REQUIRE_THROWS_AS(c.handle(3, 7), IndexError);
}

TEST_CASE("handles: a failed edit changes none; a split keeps the split cell's handle") {
  Complex c = sheet(2, 1);
  const auto volumes = tag_and_handle(c, 3);
  const auto edges = tag_and_handle(c, 1);
  REQUIRE_THROWS_AS(c.edit([](Editor& ed) {
    ed.remove(ed.cell(3, 0));
    ed.remove(ed.cell(2, 999));
  }),
                    IndexError);
  require_valid(c, {12, 20, 11, 2});
  for (CellId x = 0; x < 2; ++x) REQUIRE(c.id_of(volumes[static_cast<std::size_t>(x)]) == x);
  c.edit([](Editor& ed) { ed.split_edge(ed.cell(1, 3)); });
  require_valid(c, {13, 21, 11, 2});
  REQUIRE(c.id_of(edges[3]) == 3);
  c.field(1, "tag").values<std::int64_t>()[20] = 20;
  auto with_new = edges;
  with_new.push_back(c.handle(1, 20));
  REQUIRE(with_new.back() != edges[3]);
  require_handles_follow(c, 1, with_new);
}

TEST_CASE("handles: after a sew the absorbed cells' handles raise, the survivors' stay") {
  Complex c = sheet(2, 1);
  const auto faces = tag_and_handle(c, 2);
  const auto vertices = tag_and_handle(c, 0);
  // The two end faces x = 0 and x = 2 of the sheet face each other once it is rolled;
  // sewing them needs no geometry.
  const auto boundary = c.boundary(2);
  CellId a = -1, b = -1;
  const auto px = c.field(0, "px").values<const double>();
  for (CellId f : boundary) {
    const auto vs = c.incident(2, f, 0);
    bool all0 = true, all2 = true;
    for (Index v : vs) {
      all0 &= px[static_cast<std::size_t>(v)] == 0.0;
      all2 &= px[static_cast<std::size_t>(v)] == 2.0;
    }
    if (all0) a = f;
    if (all2) b = f;
  }
  REQUIRE(a >= 0);
  REQUIRE(b >= 0);
  const Index va = c.incident(2, a, 0)[0];
  // The vertex of b at the same y and z, so the pairing does not twist.
  const auto py = c.field(0, "py").values<const double>(), pz = c.field(0, "pz").values<const double>();
  Index vb = -1;
  for (Index v : c.incident(2, b, 0))
    if (py[static_cast<std::size_t>(v)] == py[static_cast<std::size_t>(va)] &&
        pz[static_cast<std::size_t>(v)] == pz[static_cast<std::size_t>(va)])
      vb = v;
  const Renaming r = c.sew(std::vector<SewPair>{{a, b, va, vb}});
  require_valid(c, {8, 16, 10, 2});
  const Index survivor = r(2, a);
  REQUIRE(r(2, b) == survivor);
  REQUIRE(c.alive(faces[static_cast<std::size_t>(a)]) != c.alive(faces[static_cast<std::size_t>(b)]));
  for (std::size_t f : {static_cast<std::size_t>(a), static_cast<std::size_t>(b)})
    if (c.alive(faces[f])) REQUIRE(c.id_of(faces[f]) == survivor);
  // The merged vertices: four of the eight handles on the two end faces' vertices raise.
  int vertices_gone = 0;
  for (const CellHandle& h : vertices) vertices_gone += !c.alive(h);
  REQUIRE(vertices_gone == 4);
  for (const CellHandle& h : vertices)
    if (c.alive(h)) REQUIRE(c.id_of(h) == r(0, h.taken_as));
}

TEST_CASE("handles: valid in copies, not in other complexes") {
  Complex c = sheet(3, 1);
  const auto volumes = tag_and_handle(c, 3);
  Complex d = c.copy();
  d.edit([](Editor& ed) { ed.remove(ed.cell(3, 0)); });
  REQUIRE_FALSE(d.alive(volumes[0]));
  REQUIRE(d.id_of(volumes[2]) == 0);
  REQUIRE(c.id_of(volumes[0]) == 0);
  REQUIRE(c.id_of(volumes[2]) == 2);
  Complex other = sheet(3, 1);
  REQUIRE_FALSE(other.alive(volumes[1]));
  REQUIRE_THROWS_AS(other.id_of(volumes[1]), IndexError);
  REQUIRE_FALSE(c.alive(CellHandle{7, volumes[1].key, 1}));
}

TEST_CASE("handles: random removals and splits on a grid never name another cell") {
  Complex c = grid(12, 9);
  auto faces = tag_and_handle(c, 2);
  auto edges = tag_and_handle(c, 1);
  std::mt19937 rng(7);
  for (int step = 0; step < 40; ++step) {
    const CellId n2 = c.count(2);
    if (step % 3 == 2) {
      const CellId e = std::uniform_int_distribution<CellId>(0, c.count(1) - 1)(rng);
      c.edit([e](Editor& ed) { ed.split_edge(ed.cell(1, e)); });
      // The new half has no tag yet: give it the next one and a handle.
      const auto tags = c.field(1, "tag").values<std::int64_t>();
      tags.back() = static_cast<std::int64_t>(edges.size());
      edges.push_back(c.handle(1, c.count(1) - 1));
    } else {
      const CellId f = std::uniform_int_distribution<CellId>(0, n2 - 1)(rng);
      c.edit([f](Editor& ed) { ed.remove(ed.cell(2, f)); });
      REQUIRE(c.count(2) == n2 - 1);
    }
    REQUIRE(c.is_valid());
    require_handles_follow(c, 2, faces);
    require_handles_follow(c, 1, edges);
  }
}
