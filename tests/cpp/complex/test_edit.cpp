// Complex::edit: the local map operations (split, remove, contract) one by one and
// combined, with exact counts, validity, Betti numbers, values and rollback.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "check_complex.hpp"
#include "complex/complex_access.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/core/error.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {

std::vector<CellId> betti(const Complex& c) {
  return c.betti();
}

template <class T>
std::vector<T> as_vector(std::span<const T> s) {
  return {s.begin(), s.end()};
}

/// The rows of `a` read from its blocks (faces_of, ...) against the flat arrays of `b`.
void require_rows_equal(const View& a, const View& b) {
  const int D = a.dimension();
  for (int d = 1; d <= D; ++d)
    for (std::size_t i = 0; i < static_cast<std::size_t>(b.count(d)); ++i)
      REQUIRE(as_vector(a.faces_of(d, i)) == as_vector(b.faces(d).row(i)));
  for (int d = 0; d < D; ++d)
    for (std::size_t i = 0; i < static_cast<std::size_t>(b.count(d)); ++i)
      REQUIRE(as_vector(a.cofaces_of(d, i)) == as_vector(b.cofaces(d).row(i)));
  const auto signs = b.top_orientation();
  for (std::size_t i = 0; i < static_cast<std::size_t>(b.count(D)); ++i) {
    const auto offset = static_cast<std::size_t>(b.faces(D).offsets[i]);
    REQUIRE(as_vector(a.orientation_of(i)) ==
            std::vector<std::int8_t>(
                signs.begin() + static_cast<std::ptrdiff_t>(offset),
                signs.begin() + static_cast<std::ptrdiff_t>(offset + b.faces(D).row_size(i))));
    if (D >= 2) REQUIRE(as_vector(a.loop_of(i)) == as_vector(b.loops().row(i)));
  }
}

void require_same(const View& a, const View& b) {
  const int D = a.dimension();
  REQUIRE(a.counts() == b.counts());
  require_rows_equal(a, b);
  for (int d = 1; d <= D; ++d) REQUIRE(a.faces(d) == b.faces(d));
  for (int d = 0; d < D; ++d) REQUIRE(a.cofaces(d) == b.cofaces(d));
  REQUIRE(a.loops() == b.loops());
  const auto sa = a.top_orientation(), sb = b.top_orientation();
  REQUIRE(std::vector<std::int8_t>(sa.begin(), sa.end()) == std::vector<std::int8_t>(sb.begin(), sb.end()));
}

/// Edits with the view cached before, and checks that the view derived from it (the
/// changed rows read from the map, the other blocks shared) is the fresh snapshot,
/// and that the view held before the edit still reads as it did.
Renaming edit_checked(Complex& c, const std::function<void(Editor&)>& body) {
  const std::shared_ptr<const View> before = c.view();
  const std::shared_ptr<const View> before_copy = c.copy().view();
  const auto renaming = c.edit(body);
  // The derivation itself, never falling back to a snapshot (the complexes here are
  // small: an edit changes a large part of them).
  const auto derived =
      detail::ComplexAccess::backend(c).view_after_ops(before, renaming, c.topology_version(), 1.0);
  const std::shared_ptr<const View> fresh = c.copy().view();
  REQUIRE(derived);
  std::ostringstream changes;
  for (int d = 0; d <= c.dimension(); ++d) {
    changes << "d" << d << " before " << renaming.before()[d] << " after " << renaming.after()[d] << ":";
    for (const auto& ch : renaming.changes(d)) changes << " " << ch.from << "->" << ch.to;
    changes << "\n";
  }
  INFO(changes.str());
  {
    INFO("the view derived from the one before");
    require_same(*derived, *fresh);
  }
  {
    INFO("the complex's own view");
    require_same(*c.view(), *fresh);
  }
  INFO("the view held before the edit");
  require_rows_equal(*before, *before_copy);
  return renaming;
}

CellId find_vertex(const Complex& c, double x, double y, double z) {
  auto px = c.field(0, "px").values<const double>(), py = c.field(0, "py").values<const double>();
  auto pz = c.field(0, "pz").values<const double>();
  for (CellId v = 0; v < c.count(0); ++v)
    if (std::abs(px[v] - x) < 1e-12 && std::abs(py[v] - y) < 1e-12 && std::abs(pz[v] - z) < 1e-12) return v;
  return -1;
}

CellId edge_between(const Complex& c, CellId a, CellId b) {
  for (Index e : c.cofaces(0, a)) {
    auto f = c.faces(1, e);
    if ((f[0] == a && f[1] == b) || (f[0] == b && f[1] == a)) return e;
  }
  return -1;
}

}  // namespace

TEST_CASE("edit: split_edge inserts a vertex and a new half") {
  Complex c = sheet(1, 1);
  const CellId e = edge_between(c, find_vertex(c, 0, 0, 0), find_vertex(c, 1, 0, 0));
  REQUIRE(e >= 0);
  edit_checked(c, [&](Editor& ed) {
    EditCell half;
    const EditCell v = ed.split_edge(ed.cell(1, e), &half);
    REQUIRE(v.dim == 0);
    REQUIRE(half.dim == 1);
    REQUIRE(ed.id(half) != e);
    auto px = ed.values().table(0).get("px").values<double>();
    px[static_cast<std::size_t>(ed.id(v))] = 0.5;
  });
  require_valid(c, {9, 13, 6, 1});
  REQUIRE(betti(c) == std::vector<CellId>{1, 0, 0, 0});
  const CellId m = find_vertex(c, 0.5, 0, 0);
  REQUIRE(m >= 0);
  REQUIRE(c.cofaces(0, m).size() == 2);
}

TEST_CASE("edit: cell division cuts a cube by a face through its middle") {
  Complex c = sheet(1, 1);
  // The four edges along x, their midpoints, and the loop around them.
  const double corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // (y, z) around the x axis
  edit_checked(c, [&](Editor& ed) {
    std::vector<EditCell> mid;
    for (const auto& yz : corners) {
      const CellId e = edge_between(c, find_vertex(c, 0, yz[0], yz[1]), find_vertex(c, 1, yz[0], yz[1]));
      REQUIRE(e >= 0);
      mid.push_back(ed.split_edge(ed.cell(1, e)));
    }
    // Each side face holds two consecutive midpoints.
    for (int k = 0; k < 4; ++k) {
      const EditCell a = mid[static_cast<std::size_t>(k)], b = mid[static_cast<std::size_t>((k + 1) % 4)];
      bool cut = false;
      for (CellId f = 0; f < 6 && !cut; ++f) {
        int hits = 0;
        for (EditCell v : ed.vertices_of(ed.cell(2, f))) hits += ed.id(v) == ed.id(a) || ed.id(v) == ed.id(b);
        if (hits == 2) {
          ed.split_face(ed.cell(2, f), a, b);
          cut = true;
        }
      }
      REQUIRE(cut);
    }
    EditCell other;
    const EditCell volume = ed.cell(3, 0);
    const EditCell wall = ed.split_volume(volume, mid, &other);
    REQUIRE(wall.dim == 2);
    // The two halves: one kept the id, the other took the next one.
    REQUIRE(std::set<CellId>{ed.id(other), ed.id(volume)} == std::set<CellId>{0, 1});
  });
  require_valid(c, {12, 20, 11, 2});
  REQUIRE(betti(c) == std::vector<CellId>{1, 0, 0, 0});
  // The wall is shared by the two halves.
  CellId shared = 0;
  for (CellId f = 0; f < c.count(2); ++f) shared += c.cofaces(2, f).size() == 2;
  REQUIRE(shared == 1);
}

TEST_CASE("edit: death removes a volume and keeps its neighbours") {
  SECTION("the middle cube of three") {
    Complex c = sheet(3, 1);
    edit_checked(c, [](Editor& ed) { ed.remove(ed.cell(3, 1)); });
    require_valid(c, {16, 24, 12, 2});
    REQUIRE(betti(c) == std::vector<CellId>{2, 0, 0, 0});
  }
  SECTION("an end cube") {
    Complex c = sheet(3, 1);
    edit_checked(c, [](Editor& ed) { ed.remove(ed.cell(3, 0)); });
    require_valid(c, {12, 20, 11, 2});
    REQUIRE(betti(c) == std::vector<CellId>{1, 0, 0, 0});
  }
}

TEST_CASE("edit: contracting an interior edge of a grid merges its vertices") {
  Complex g = grid(2, 2);
  CellId e = -1;
  for (CellId x = 0; x < g.count(1) && e < 0; ++x)
    if (g.cofaces(1, x).size() == 2) e = x;
  REQUIRE(e >= 0);
  auto px = g.field(0, "px").values<const double>(), py = g.field(0, "py").values<const double>();
  const auto ends = g.faces(1, e);
  const double mx = 0.5 * (px[ends[0]] + px[ends[1]]), my = 0.5 * (py[ends[0]] + py[ends[1]]);
  const std::size_t degree = g.cofaces(0, ends[0]).size() + g.cofaces(0, ends[1]).size() - 2;
  edit_checked(g, [&](Editor& ed) { ed.contract(ed.cell(1, e)); });
  require_valid(g, {8, 11, 4, 0});
  REQUIRE(betti(g) == std::vector<CellId>{1, 0, 0});
  int triangles = 0;
  for (CellId f = 0; f < 4; ++f) triangles += g.faces(2, f).size() == 3;
  REQUIRE(triangles == 2);
  // The merged vertex averages its two ends (the float64 policy).
  bool found = false;
  auto qx = g.field(0, "px").values<const double>(), qy = g.field(0, "py").values<const double>();
  for (CellId v = 0; v < g.count(0); ++v)
    found |= std::abs(qx[v] - mx) < 1e-12 && std::abs(qy[v] - my) < 1e-12 && g.cofaces(0, v).size() == degree;
  REQUIRE(found);
}

TEST_CASE("edit: an operation that fails rolls the whole edit back") {
  Complex c = sheet(2, 1);
  REQUIRE_THROWS_AS(c.edit([](Editor& ed) {
    ed.remove(ed.cell(3, 1));
    ed.split_edge(ed.cell(1, 0));
    ed.remove(ed.cell(2, 999));
  }),
                    IndexError);
  require_valid(c, {12, 20, 11, 2});
  // A cell that went with an earlier removal of the same edit cannot be named.
  REQUIRE_THROWS_WITH(c.edit([](Editor& ed) {
    ed.remove(ed.cell(3, 0));
    ed.split_edge(ed.cell(1, 0));
  }),
                      Catch::Matchers::Contains("was removed"));
  require_valid(c, {12, 20, 11, 2});
  SECTION("adjacent vertices of a 2-cell cannot take a chord") {
    Complex t = triangle();
    REQUIRE_THROWS_AS(t.edit([](Editor& ed) { ed.split_face(ed.cell(2, 0), ed.cell(0, 0), ed.cell(0, 1)); }),
                      TopologyError);
    require_valid(t, {3, 3, 1, 0});
  }
  SECTION("a cell of the wrong dimension") {
    REQUIRE_THROWS_AS(c.edit([](Editor& ed) { ed.split_edge(ed.cell(2, 0)); }), ValueError);
    require_valid(c, {12, 20, 11, 2});
  }
}

TEST_CASE("edit: the derived view after many operations in one edit and after several edits") {
  SECTION("2D: splits, chords, a contraction and a removal on a grid") {
    Complex g = grid(3, 3);
    edit_checked(g, [](Editor& ed) {
      const EditCell m = ed.split_edge(ed.cell(1, 4));
      const auto vs = ed.vertices_of(ed.cell(2, 0));
      // A chord from the new vertex (if it is on 2-cell 0) or between opposite corners.
      if (std::find_if(vs.begin(), vs.end(), [&](EditCell v) { return ed.id(v) == ed.id(m); }) != vs.end()) {
        for (EditCell v : vs)
          if (ed.id(v) != ed.id(m)) {
            try {
              ed.split_face(ed.cell(2, 0), m, v);
              break;
            } catch (const TopologyError&) {
            }
          }
      } else {
        ed.split_face(ed.cell(2, 0), vs[0], vs[2]);
      }
      ed.split_edge(ed.cell(1, 10));
    });
    REQUIRE(g.is_valid());
    edit_checked(g, [](Editor& ed) { ed.remove(ed.cell(2, 8)); });
    REQUIRE(g.is_valid());
    CellId interior = -1;
    for (CellId e = 0; e < g.count(1) && interior < 0; ++e)
      if (g.cofaces(1, e).size() == 2) interior = e;
    edit_checked(g, [&](Editor& ed) { ed.contract(ed.cell(1, interior)); });
    REQUIRE(g.is_valid());
  }
  SECTION("3D: a division next to a death") {
    Complex c = sheet(3, 2);
    edit_checked(c, [](Editor& ed) { ed.remove(ed.cell(3, 5)); });
    const CellId e = edge_between(c, find_vertex(c, 0, 0, 0), find_vertex(c, 1, 0, 0));
    edit_checked(c, [&](Editor& ed) { ed.split_edge(ed.cell(1, e)); });
    REQUIRE(c.is_valid());
  }
}

namespace {

/// One random local edit: a split edge, a chord across a 2-cell (exact counts known)
/// or the removal of a top cell; returns the counts expected after it (-1: unknown).
Counts random_edit(Complex& c, std::mt19937& random, bool hold_view) {
  const int D = c.dimension();
  // Without a reader holding the view, the edit's new view takes the old one's blocks.
  auto edit_checked = [&](Complex& x, const std::function<void(Editor&)>& body) {
    if (hold_view) return ::edit_checked(x, body);
    x.view();
    const Renaming r = x.edit(body);
    require_same(*x.view(), *x.copy().view());
    return r;
  };
  Counts expected = c.counts();
  auto pick = [&](int d) { return static_cast<CellId>(random() % static_cast<std::uint32_t>(c.count(d))); };
  const auto kind = random() % 3;
  INFO("kind " << kind);
  switch (kind) {
    case 0: {
      const CellId e = pick(1);
      edit_checked(c, [&](Editor& ed) { ed.split_edge(ed.cell(1, e)); });
      ++expected[0];
      ++expected[1];
      break;
    }
    case 1: {
      CellId f = pick(2);
      while (c.faces(2, f).size() < 4) f = pick(2);
      edit_checked(c, [&](Editor& ed) {
        const auto vs = ed.vertices_of(ed.cell(2, f));
        ed.split_face(ed.cell(2, f), vs[0], vs[2]);
      });
      ++expected[1];
      ++expected[2];
      break;
    }
    default: {
      const CellId top = pick(D);
      edit_checked(c, [&](Editor& ed) { ed.remove(ed.cell(D, top)); });
      --expected[static_cast<std::size_t>(D)];
      for (int d = 0; d < D; ++d) expected[static_cast<std::size_t>(d)] = -1;
    }
  }
  return expected;
}

void random_edits(Complex& c, int edits, std::uint32_t seed) {
  std::mt19937 random(seed);
  for (int k = 0; k < edits && c.count(c.dimension()) > 1; ++k) {
    INFO("edit " << k);
    const Counts expected = random_edit(c, random, k % 2 == 0);
    REQUIRE(c.is_valid());
    for (int d = 0; d <= c.dimension(); ++d)
      if (expected[static_cast<std::size_t>(d)] >= 0)
        REQUIRE(c.count(d) == expected[static_cast<std::size_t>(d)]);
  }
}

}  // namespace

TEST_CASE(
    "edit: the derived view equals a snapshot after random edits, and the view held before is unchanged") {
  // Large enough that an edit changes a small part of the complex, so that the view
  // is derived (not snapshot) on c.view() too, across more than one block of rows.
  SECTION("2D grid of 40 x 30 squares") {
    Complex g = grid(40, 30);
    random_edits(g, 60, 7);
  }
  SECTION("3D sheet of 40 x 30 cubes") {
    Complex c = sheet(40, 30);
    random_edits(c, 40, 11);
  }
}

namespace {

/// Every cell's faces and every vertex's position: what an edit's result is made of.
std::vector<std::vector<CellId>> cells_and_points(const Complex& c) {
  std::vector<std::vector<CellId>> out;
  for (int d = 1; d <= c.dimension(); ++d)
    for (CellId i = 0; i < c.count(d); ++i) {
      const auto f = c.faces(d, i);
      out.emplace_back(f.begin(), f.end());
    }
  auto px = c.field(0, "px").values<const double>();
  for (CellId v = 0; v < c.count(0); ++v) out.push_back({static_cast<CellId>(std::llround(px[v] * 1e9))});
  return out;
}

}  // namespace

TEST_CASE("edit: a copy, and a copy of a copy, edit exactly as the original does") {
  // Each cell of a copy starts its edits from the copy of the original's dart (not
  // from whichever dart CGAL's address-keyed copy met first).
  const std::vector<std::function<Complex()>> builders{[] { return icosahedron(); },
                                                       [] { return grid(3, 2); }};
  for (const auto& build : builders)
    for (CellId e = 0; e < build().count(1); ++e) {
      Complex original = build();
      Complex copy = build().copy().copy();
      const Renaming a = original.edit([&](Editor& ed) { ed.contract(ed.cell(1, e)); });
      const Renaming b = copy.edit([&](Editor& ed) { ed.contract(ed.cell(1, e)); });
      INFO("edge " << e);
      REQUIRE(cells_and_points(copy) == cells_and_points(original));
      for (int d = 0; d <= original.dimension(); ++d) REQUIRE(a.table(d) == b.table(d));
    }
}
