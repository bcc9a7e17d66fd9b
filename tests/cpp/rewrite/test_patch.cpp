// Applying patches: the surgery (3D sheet, 2D ring), subdivisions against their
// stencils, division, death, collapse; exact counts, validity and Betti numbers after
// every step; the same result on any number of threads; failed commits leave the map
// as it was.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/core/error.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/models/subdivision.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
using topocoll::testing::require_valid;

namespace {

using P3 = std::array<double, 3>;

P3 position(const Complex& c, CellId v) {
  const bool z = c.fields(0).contains("pz");
  return {c.field(0, "px").values<const double>()[v], c.field(0, "py").values<const double>()[v],
          z ? c.field(0, "pz").values<const double>()[v] : 0.0};
}

std::vector<P3> positions(const Complex& c) {
  std::vector<P3> out;
  for (CellId v = 0; v < c.count(0); ++v) out.push_back(position(c, v));
  return out;
}

void set_position(Complex& c, CellId v, const P3& p) {
  c.field(0, "px").values<double>()[v] = p[0];
  c.field(0, "py").values<double>()[v] = p[1];
  if (c.fields(0).contains("pz")) c.field(0, "pz").values<double>()[v] = p[2];
}

double distance(const P3& a, const P3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// The sheet curled onto the closing wedge (vertex (i, j, k) from its flat position).
Complex curled_sheet(CellId nx, CellId ny) {
  Complex c = sheet(nx, ny);
  for (CellId v = 0; v < c.count(0); ++v) {
    const P3 p = position(c, v);
    set_position(
        c, v,
        wedge_position(std::lround(p[0]), std::lround(p[1]), static_cast<int>(std::lround(p[2])), nx, 1.0));
  }
  return c;
}

/// A row of nx squares bent into the ring it closes into (2D).
Complex curled_row(CellId nx) {
  Complex c = grid(nx, 1);
  for (CellId v = 0; v < c.count(0); ++v) {
    const P3 p = position(c, v);
    const P3 w = wedge_position(std::lround(p[0]), 0, static_cast<int>(std::lround(p[1])), nx, 1.0);
    set_position(c, v, {w[0], w[2], 0});
  }
  return c;
}

std::vector<CellId> vertex_neighbours(const Complex& c, CellId v) {
  std::vector<CellId> out;
  for (Index e : c.cofaces(0, v)) {
    const auto f = c.faces(1, e);
    out.push_back(f[0] == v ? f[1] : f[0]);
  }
  return out;
}

std::vector<CellId> face_vertices(const Complex& c, CellId f) {
  std::set<CellId> vs;
  for (Index e : c.faces(2, f))
    for (Index v : c.faces(1, e)) vs.insert(v);
  return {vs.begin(), vs.end()};
}

ApplyResult run(Complex& c, const CompiledPatch& p, int threads, std::int64_t iterations = 1) {
  ApplyOptions o;
  o.threads = threads;
  o.iterations = iterations;
  return apply(c, p, o);
}

}  // namespace

TEST_CASE("surgery: the curled 20x2 sheet becomes a closed tube") {
  for (int threads : {1, 2}) {
    INFO(threads << " threads");
    Complex c = curled_sheet(20, 2);
    require_valid(c, {126, 267, 182, 40});
    REQUIRE(c.betti() == std::vector<CellId>{1, 0, 0, 0});
    // The x = nx end is off by less than epsilon: merged vertices take the average.
    std::vector<std::pair<P3, P3>> expected;
    const std::vector<P3> before = positions(c);
    for (CellId j = 0; j <= 2; ++j)
      for (int k = 0; k < 2; ++k) {
        const CellId end = (20 * 3 + j) * 2 + k, start = j * 2 + k;
        P3 p = before[static_cast<std::size_t>(end)];
        p[1] += 0.01;
        set_position(c, end, p);
        P3 avg = before[static_cast<std::size_t>(start)];
        avg[1] += 0.005;
        expected.emplace_back(before[static_cast<std::size_t>(start)], avg);
      }
    const CompiledPatch s(models::surgery(3, 0.05), c);
    const ApplyResult r = run(c, s, threads);
    REQUIRE(r.applied[0] == 2);  // both pairs of end faces, though they share an edge
    require_valid(c, {120, 260, 180, 40});
    REQUIRE(c.betti() == std::vector<CellId>{1, 1, 0, 0});
    REQUIRE(c.boundary(2).size() == 120);  // inner wall, outer wall, two rims: 40 faces each
    for (const auto& [was, avg] : expected) {
      double best = 1e9;
      for (const P3& p : positions(c)) best = std::min(best, distance(p, avg));
      REQUIRE(best < 1e-12);
    }
    // Nothing left to merge.
    REQUIRE(run(c, s, threads).applied[0] == 0);
    require_valid(c, {120, 260, 180, 40});
  }
}

TEST_CASE("surgery: the result does not depend on the thread count") {
  Complex one = curled_sheet(20, 2), two = curled_sheet(20, 2);
  run(one, CompiledPatch(models::surgery(3, 0.05), one), 1);
  run(two, CompiledPatch(models::surgery(3, 0.05), two), 2);
  REQUIRE(positions(one) == positions(two));
  for (int d = 0; d <= 3; ++d)
    for (CellId x = 0; x < one.count(d); ++x)
      if (d > 0) REQUIRE(testing::as_vector(one.faces(d, x)) == testing::as_vector(two.faces(d, x)));
}

TEST_CASE("surgery: one pair at a time (sequential, gillespie) closes the tube too") {
  for (Strategy strategy : {Strategy::sequential, Strategy::gillespie}) {
    INFO(name(strategy));
    Complex c = curled_sheet(20, 2);
    const CompiledPatch s(models::surgery(3, 0.05), c);
    ApplyOptions o;
    o.strategy = strategy;
    o.seed = 7;
    REQUIRE(apply(c, s, o).applied[0] == 1);
    require_valid(c, {122, 263, 181, 40});
    // The second pair's corners on the shared edge are one vertex now.
    REQUIRE(apply(c, s, o).applied[0] == 1);
    require_valid(c, {120, 260, 180, 40});
    REQUIRE(c.betti() == std::vector<CellId>{1, 1, 0, 0});
    REQUIRE(apply(c, s, o).applied[0] == 0);
  }
}

TEST_CASE("surgery: end faces that meet with a twist are not merged") {
  // The x = nx end mirrored in y: its faces lie on the x = 0 ones, but pairing their
  // vertices as they lie would glue the sheet with a twist (it went through itself);
  // the sewing, which turns the two loops opposite ways, would pair others.
  Complex c = curled_sheet(20, 2);
  auto py = c.field(0, "py").values<double>();
  for (CellId v = 0; v < c.count(0); ++v)
    if (v >= (20 * 3) * 2) py[v] = 2.0 - py[v];
  const CompiledPatch s(models::surgery(3, 0.05), c);
  REQUIRE(s.match(c, {}, 1).size() == 0);
  REQUIRE(run(c, s, 2).applied[0] == 0);
  require_valid(c, {126, 267, 182, 40});
  SECTION("2D: a row bent with a twist (a Mobius strip) is not merged either") {
    Complex r = curled_row(12);
    auto ry = r.field(0, "py").values<double>();
    auto rx = r.field(0, "px").values<double>();
    // Swap the two vertices of the x = nx end edge.
    const CellId a = 12 * 2, b = 12 * 2 + 1;
    std::swap(rx[a], rx[b]);
    std::swap(ry[a], ry[b]);
    const CompiledPatch s2(models::surgery(2, 0.05), r);
    REQUIRE(s2.match(r, {}, 1).size() == 0);
    require_valid(r, {26, 37, 12, 0});
  }
}

TEST_CASE("surgery: a flat or half-open sheet does not merge") {
  Complex c = sheet(20, 2);
  REQUIRE(run(c, CompiledPatch(models::surgery(3, 0.05), c), 2).applied[0] == 0);
  require_valid(c, {126, 267, 182, 40});
}

TEST_CASE("surgery: tried after local edits, it matches as on a fresh copy and keeps its plan") {
  Complex c = curled_sheet(20, 2);
  const CompiledPatch s(models::surgery(3, 0.05), c);
  c.view();
  // Two volumes of the front row (j = 0) away from the ends: each takes its top,
  // bottom and front faces and the two edges along x only those held.
  c.edit([](Editor& ed) { ed.remove(ed.cell(3, 8 * 2)); });
  require_valid(c, {126, 265, 179, 39});
  c.edit([](Editor& ed) { ed.remove(ed.cell(3, 12 * 2)); });
  require_valid(c, {126, 263, 176, 38});
  // More boundary faces (128) than vertices (126) now: the anchor stays f1, whose
  // candidates bind their corners too.
  REQUIRE_THAT(s.explain(c), Catch::Matchers::Contains("anchor f1"));
  Complex fresh = c.copy();  // its view is a snapshot
  const PatchMatches derived = s.match(c, {}, 2), snapshot = s.match(fresh, {}, 2);
  REQUIRE(derived.size() > 0);  // each pair in every rotation of its corners; the apply picks one
  REQUIRE(derived.cells == snapshot.cells);
  REQUIRE(run(c, s, 2).applied[0] == 2);
  require_valid(c, {120, 256, 174, 38});
  REQUIRE(c.betti() == std::vector<CellId>{1, 1, 0, 0});
}

namespace {
/// The symbol field `end` of the 2-cells of a sheet: 'start on the faces of x = 0,
/// 'finish on those of x = nx (from the flat sheet's vertex ids), absent elsewhere.
void tag_end_faces(Complex& c, CellId nx, CellId ny) {
  Column& end = c.fields(2).add("end", FieldType::symbol(), false);
  const Symbol start = c.values().symbols().intern("start"), finish = c.values().symbols().intern("finish");
  for (CellId f = 0; f < c.count(2); ++f) {
    std::set<CellId> column;
    for (Index v : c.incident(2, f, 0)) column.insert(v / (2 * (ny + 1)));
    if (column.size() != 1 || (*column.begin() != 0 && *column.begin() != nx)) continue;
    end.write_symbol(static_cast<std::size_t>(f), *column.begin() == 0 ? start.id : finish.id);
  }
}
}  // namespace

TEST_CASE("surgery kept to the ends: boundary faces that meet elsewhere stay apart") {
  const models::SurgeryEnds ends{"end", "start", "finish"};
  SECTION("the curled sheet: the tagged end faces merge, both pairs") {
    Complex c = curled_sheet(20, 2);
    tag_end_faces(c, 20, 2);
    const CompiledPatch s(models::surgery(3, 0.05, 0, ends), c);
    REQUIRE(run(c, s, 2).applied[0] == 2);
    require_valid(c, {120, 260, 180, 40});
    REQUIRE(c.betti() == std::vector<CellId>{1, 1, 0, 0});
  }
  SECTION("a sheet rolled past a full turn: its windings touch, its ends do not meet") {
    // Wound as a spiral on the ring of 18 cubes, one cell thickness inwards per turn:
    // the 20x2 sheet's cubes 18 and 19 lie inside cubes 0 and 1, their outer walls on
    // the inner walls there (boundary faces all, in orientations a merge accepts).
    Complex c = sheet(20, 2);
    for (CellId v = 0; v < c.count(0); ++v) {
      const P3 p = position(c, v);
      const CellId i = std::lround(p[0]);
      const int k = static_cast<int>(std::lround(p[2])) + (i >= 18 ? 1 : 0);
      set_position(c, v, wedge_position(i, std::lround(p[1]), k, 18, 1.0));
    }
    tag_end_faces(c, 20, 2);
    const CompiledPatch any(models::surgery(3, 0.05), c);
    // The unrestricted surgery glues the windings together: a loop with the Betti
    // numbers of a tube (a strip glued onto itself), but not the tube's cells.
    Complex glued = c.copy();
    REQUIRE(run(glued, any, 1).applied[0] == 4);
    REQUIRE(glued.is_valid());
    REQUIRE(glued.betti() == std::vector<CellId>{1, 1, 0, 0});
    REQUIRE(glued.counts()[2] == 182 - 4);
    const CompiledPatch kept(models::surgery(3, 0.05, 0, ends), c);
    REQUIRE(kept.match(c, {}, 1).size() == 0);
    REQUIRE(run(c, kept, 1).applied[0] == 0);
    require_valid(c, {126, 267, 182, 40});
  }
  SECTION("only tagged faces are candidates, and each side keeps its symbol") {
    Complex c = curled_sheet(20, 2);
    c.fields(2).add("end", FieldType::symbol(), false);
    const CompiledPatch s(models::surgery(3, 0.05, 0, ends), c);
    REQUIRE(s.match(c, {}, 1).size() == 0);
  }
  REQUIRE_THROWS_AS(models::surgery(3, 0.05, 0, {"end", "start", ""}), ValueError);
}

TEST_CASE("surgery: the 2D row of squares becomes a ring") {
  Complex c = curled_row(12);
  require_valid(c, {26, 37, 12, 0});
  const ApplyResult r = run(c, CompiledPatch(models::surgery(2, 0.05), c), 2);
  REQUIRE(r.applied[0] == 1);
  require_valid(c, {24, 36, 12, 0});
  REQUIRE(c.betti() == std::vector<CellId>{1, 1, 0});
}

TEST_CASE("loop subdivision of the icosahedron: counts and the stencils") {
  Complex c = icosahedron();
  for (int level = 1; level <= 3; ++level) {
    INFO("level " << level);
    const CellId nv = c.count(0);
    const std::vector<P3> old = positions(c);
    // The expected positions from the old mesh.
    std::vector<P3> moved(static_cast<std::size_t>(nv));
    for (CellId v = 0; v < nv; ++v) {
      const auto nb = vertex_neighbours(c, v);
      const double n = static_cast<double>(nb.size());
      const double t = 0.375 + 0.25 * std::cos(2 * M_PI / n), beta = (0.625 - t * t) / n;
      for (int a = 0; a < 3; ++a) {
        double s = 0;
        for (CellId u : nb) s += old[static_cast<std::size_t>(u)][a];
        moved[static_cast<std::size_t>(v)][a] =
            (1 - n * beta) * old[static_cast<std::size_t>(v)][a] + beta * s;
      }
    }
    std::map<std::pair<CellId, CellId>, P3> edge_point;
    for (CellId e = 0; e < c.count(1); ++e) {
      const auto ab = c.faces(1, e);
      std::vector<CellId> opposite;
      for (Index f : c.cofaces(1, e))
        for (CellId v : face_vertices(c, f))
          if (v != ab[0] && v != ab[1]) opposite.push_back(v);
      REQUIRE(opposite.size() == 2);
      P3 p;
      for (int a = 0; a < 3; ++a)
        p[a] = 0.375 * (old[ab[0]][a] + old[ab[1]][a]) + 0.125 * (old[opposite[0]][a] + old[opposite[1]][a]);
      edge_point[{std::min(ab[0], ab[1]), std::max(ab[0], ab[1])}] = p;
    }
    models::refine(c, models::loop_subdivision(), 1, level % 2 + 1);
    const CellId k = 1 << (2 * level);
    require_valid(c, {10 * k + 2, 30 * k, 20 * k, 0});
    REQUIRE(c.betti() == std::vector<CellId>{1, 0, 1});
    // Old vertices keep their ids; each new vertex has the two ends of its edge as
    // its only old neighbours.
    for (CellId v = 0; v < nv; ++v)
      REQUIRE(distance(position(c, v), moved[static_cast<std::size_t>(v)]) < 1e-12);
    for (CellId v = nv; v < c.count(0); ++v) {
      std::vector<CellId> ends;
      for (CellId u : vertex_neighbours(c, v))
        if (u < nv) ends.push_back(u);
      REQUIRE(ends.size() == 2);
      const P3 want = edge_point.at({std::min(ends[0], ends[1]), std::max(ends[0], ends[1])});
      REQUIRE(distance(position(c, v), want) < 1e-12);
    }
  }
}

TEST_CASE("catmull-clark subdivision of the cube: counts and the stencils") {
  Complex c = cube_surface();
  const std::vector<std::array<CellId, 3>> counts{{26, 48, 24}, {98, 192, 96}};
  for (int level = 1; level <= 2; ++level) {
    INFO("level " << level);
    const CellId nv = c.count(0);
    const std::vector<P3> old = positions(c);
    std::vector<P3> centroid(static_cast<std::size_t>(c.count(2)));
    for (CellId f = 0; f < c.count(2); ++f) {
      const auto vs = face_vertices(c, f);
      for (int a = 0; a < 3; ++a) {
        double s = 0;
        for (CellId v : vs) s += old[static_cast<std::size_t>(v)][a];
        centroid[static_cast<std::size_t>(f)][a] = s / static_cast<double>(vs.size());
      }
    }
    std::vector<P3> moved(static_cast<std::size_t>(nv));
    for (CellId v = 0; v < nv; ++v) {
      const auto nb = vertex_neighbours(c, v);
      const double n = static_cast<double>(nb.size());
      std::set<CellId> faces;
      for (Index e : c.cofaces(0, v))
        for (Index f : c.cofaces(1, e)) faces.insert(f);
      for (int a = 0; a < 3; ++a) {
        double F = 0, R = 0;
        for (CellId f : faces) F += centroid[static_cast<std::size_t>(f)][a];
        for (CellId u : nb)
          R += 0.5 * (old[static_cast<std::size_t>(v)][a] + old[static_cast<std::size_t>(u)][a]);
        F /= static_cast<double>(faces.size());
        R /= n;
        moved[static_cast<std::size_t>(v)][a] =
            (F + 2 * R + (n - 3) * old[static_cast<std::size_t>(v)][a]) / n;
      }
    }
    std::vector<P3> expected_new;
    for (const P3& f : centroid) expected_new.push_back(f);
    for (CellId e = 0; e < c.count(1); ++e) {
      const auto ab = c.faces(1, e), fg = c.cofaces(1, e);
      P3 p;
      for (int a = 0; a < 3; ++a)
        p[a] = 0.25 * (old[ab[0]][a] + old[ab[1]][a] + centroid[fg[0]][a] + centroid[fg[1]][a]);
      expected_new.push_back(p);
    }
    models::refine(c, models::catmull_clark(), 1, 2);
    const auto& n = counts[static_cast<std::size_t>(level - 1)];
    require_valid(c, {n[0], n[1], n[2], 0});
    REQUIRE(c.betti() == std::vector<CellId>{1, 0, 1});
    for (CellId v = 0; v < nv; ++v)
      REQUIRE(distance(position(c, v), moved[static_cast<std::size_t>(v)]) < 1e-12);
    // Every new vertex is one of the face or edge points, each used once.
    std::vector<int> used(expected_new.size(), 0);
    for (CellId v = nv; v < c.count(0); ++v) {
      const P3 p = position(c, v);
      std::size_t hit = expected_new.size();
      for (std::size_t q = 0; q < expected_new.size(); ++q)
        if (distance(p, expected_new[q]) < 1e-12) hit = q;
      REQUIRE(hit < expected_new.size());
      ++used[hit];
    }
    REQUIRE(std::all_of(used.begin(), used.end(), [](int u) { return u == 1; }));
  }
}

TEST_CASE("sierpinski: 3^n triangles, the corner triangles of the previous generation") {
  Complex c = triangle();
  // The expected triangles by their corners, generation by generation.
  using Tri = std::array<std::array<double, 2>, 3>;
  std::vector<Tri> want{{{{0, 0}, {1, 0}, {0.5, std::sqrt(3.0) / 2}}}};
  auto key = [](std::vector<std::array<double, 2>> corners) {
    std::vector<std::pair<long, long>> k;
    for (auto& p : corners) k.emplace_back(std::lround(p[0] * 1e9), std::lround(p[1] * 1e9));
    std::sort(k.begin(), k.end());
    return k;
  };
  for (int n = 1; n <= 6; ++n) {
    INFO("generation " << n);
    std::vector<Tri> next;
    for (const Tri& t : want) {
      auto mid = [&](int i, int j) {
        return std::array<double, 2>{0.5 * (t[i][0] + t[j][0]), 0.5 * (t[i][1] + t[j][1])};
      };
      next.push_back({t[0], mid(0, 1), mid(0, 2)});
      next.push_back({mid(0, 1), t[1], mid(1, 2)});
      next.push_back({mid(0, 2), mid(1, 2), t[2]});
    }
    want = std::move(next);
    models::refine(c, models::sierpinski(2), 1, n % 2 + 1);
    CellId f = 1;
    for (int i = 0; i < n; ++i) f *= 3;
    // Corner triangles touch at single vertices, which a 2-map cannot share: each
    // triangle keeps its own three vertices and edges.
    require_valid(c, {3 * f, 3 * f, f, 0});
    std::multiset<std::vector<std::pair<long, long>>> got, expected;
    for (const Tri& t : want) expected.insert(key({t[0], t[1], t[2]}));
    for (CellId x = 0; x < c.count(2); ++x) {
      std::vector<std::array<double, 2>> corners;
      for (CellId v : face_vertices(c, x)) corners.push_back({position(c, v)[0], position(c, v)[1]});
      REQUIRE(corners.size() == 3);
      got.insert(key(corners));
    }
    REQUIRE(got == expected);
  }
}

TEST_CASE("division: a flagged cube is cut in two by a face through its middle") {
  Complex c = sheet(2, 1);
  c.fields(3).add("divide", FieldType::boolean());
  auto flag = c.field(3, "divide").values<std::uint8_t>();
  flag[0] = true;
  const CompiledPatch d(models::division(), c);
  const ApplyResult r = run(c, d, 2);
  REQUIRE(r.applied[0] == 1);
  require_valid(c, {16, 28, 16, 3});
  REQUIRE(c.betti() == std::vector<CellId>{1, 0, 0, 0});
  // The four new vertices are midpoints of cube 0's edges: at coordinate 0.5 on one axis.
  int mid = 0;
  for (CellId v = 12; v < 16; ++v) {
    const P3 p = position(c, v);
    int halves = 0;
    for (double x : p) halves += std::abs(x - 0.5) < 1e-12;
    mid += halves >= 1;
  }
  REQUIRE(mid == 4);
  // No flag left: nothing more divides.
  REQUIRE(run(c, d, 2).applied[0] == 0);
  SECTION("both cubes of the sheet") {
    // If both planes cut the shared face the matches overlap and one waits a step.
    Complex e = sheet(2, 1);
    e.fields(3).add("divide", FieldType::boolean());
    auto f2 = e.field(3, "divide").values<std::uint8_t>();
    f2[0] = f2[1] = true;
    const ApplyResult both = run(e, CompiledPatch(models::division(), e), 1, 3);
    REQUIRE(both.applied[0] == 2);
    INFO(e.validation_report());
    REQUIRE(e.is_valid());
    const Counts n = e.counts();
    REQUIRE(n[3] == 4);
    REQUIRE(n[0] - n[1] + n[2] - n[3] == 1);
    REQUIRE(e.betti() == std::vector<CellId>{1, 0, 0, 0});
  }
}

TEST_CASE("death: flagged volumes are removed, their neighbours stay valid") {
  Complex c = sheet(3, 1);
  c.fields(3).add("dead", FieldType::boolean());
  c.field(3, "dead").values<std::uint8_t>()[1] = true;
  REQUIRE(run(c, CompiledPatch(models::death(3), c), 2).applied[0] == 1);
  require_valid(c, {16, 24, 12, 2});
  REQUIRE(c.betti() == std::vector<CellId>{2, 0, 0, 0});
}

TEST_CASE("collapse: a flagged edge is contracted, its vertices merged") {
  Complex g = grid(2, 2);
  g.fields(1).add("collapse", FieldType::boolean());
  CellId e = -1;
  for (CellId x = 0; x < g.count(1) && e < 0; ++x)
    if (g.cofaces(1, x).size() == 2) e = x;
  g.field(1, "collapse").values<std::uint8_t>()[e] = true;
  REQUIRE(run(g, CompiledPatch(models::collapse(), g), 2).applied[0] == 1);
  require_valid(g, {8, 11, 4, 0});
  REQUIRE(g.betti() == std::vector<CellId>{1, 0, 0});
}

TEST_CASE("a commit the map cannot realise leaves the complex as it was") {
  // A chord between adjacent vertices would bound a 2-gon: the edit is rolled back.
  Complex t = triangle();
  Patch p;
  p.name = "two_gon";
  Clause f;
  f.name = "f";
  f.dim = 2;
  f.vertices = {"a", "b", "c"};
  p.clauses = {f};
  for (const char* v : {"a", "b", "c"}) {
    Clause k;
    k.name = v;
    k.dim = 0;
    k.keep = true;
    p.clauses.push_back(k);
  }
  p.rhs = {split_face("f", "a", "b", "chord")};
  const CompiledPatch bad(p, t);
  REQUIRE_THROWS_AS(run(t, bad, 1), TopologyError);
  require_valid(t, {3, 3, 1, 0});
  REQUIRE(positions(t) == positions(triangle()));
}

TEST_CASE("partition: a fan of triangles round a new inner vertex") {
  Complex g = grid(1, 1);
  Patch p;
  p.name = "fan";
  Clause q;
  q.name = "q";
  q.dim = 2;
  q.vertices = {"a", "b", "c", "d"};
  p.clauses = {q};
  for (const char* v : {"a", "b", "c", "d"}) {
    Clause k;
    k.name = v;
    k.dim = 0;
    k.keep = true;
    p.clauses.push_back(k);
  }
  std::vector<std::pair<std::string, Expr>> centre;
  for (const char* x : {"px", "py"})
    centre.emplace_back(x, 0.25 * (field(1, x) + field(2, x) + field(3, x) + field(4, x)));
  p.rhs = {with_values(
      partition("q", {{"a", "b", "m"}, {"b", "c", "m"}, {"c", "d", "m"}, {"d", "a", "m"}}, {}, "m"), centre)};
  const ApplyResult r = run(g, CompiledPatch(p, g), 1);
  REQUIRE(r.applied[0] == 1);
  require_valid(g, {5, 8, 4, 0});
  REQUIRE(g.betti() == std::vector<CellId>{1, 0, 0});
  for (CellId f = 0; f < 4; ++f) REQUIRE(g.faces(2, f).size() == 3);
  REQUIRE(distance(position(g, 4), {0.5, 0.5, 0}) < 1e-15);
  REQUIRE(g.cofaces(0, 4).size() == 4);
}

TEST_CASE("refine checks the surface before changing anything") {
  SECTION("loop subdivision of quads") {
    Complex c = cube_surface();
    const auto before = positions(c);
    REQUIRE_THROWS_WITH(models::refine(c, models::loop_subdivision(), 1),
                        Catch::Matchers::Contains("triangles only"));
    require_valid(c, {8, 12, 6, 0});
    REQUIRE(positions(c) == before);
  }
  SECTION("catmull-clark of a surface with a boundary") {
    Complex c = grid(2, 2);
    REQUIRE_THROWS_WITH(models::refine(c, models::catmull_clark(), 1),
                        Catch::Matchers::Contains("closed surfaces only"));
    require_valid(c, {9, 12, 4, 0});
  }
  SECTION("a 3-complex") {
    Complex c = sheet(1, 1);
    REQUIRE_THROWS_AS(models::refine(c, models::sierpinski(3), 1), ValueError);
    require_valid(c, {8, 12, 6, 1});
  }
}

TEST_CASE("a patch step that would pass max_cells is refused, the complex left as it was") {
  Complex c = triangle();
  const models::Subdivision scheme = models::sierpinski();
  models::refine(c, scheme, 1);
  ApplyOptions o;
  o.max_cells = 500;
  bool refused = false;
  for (int level = 0; level < 10 && !refused; ++level) {
    for (const Transformation& t : scheme.before) apply(c, CompiledTransformation(t, c));
    for (const auto* patch : {&scheme.edges, &scheme.faces}) {
      const Counts before = c.counts();
      try {
        apply(c, CompiledPatch(*patch, c), o);
      } catch (const ResourceError& e) {
        refused = true;
        REQUIRE_THAT(std::string(e.what()), Catch::Contains("past 500 cells"));
        REQUIRE(c.counts() == before);
        REQUIRE(c.is_valid());
        break;
      }
    }
    if (!refused)
      for (const Transformation& t : scheme.after) apply(c, CompiledTransformation(t, c));
  }
  REQUIRE(refused);
  o.max_cells = -1;
  REQUIRE_THROWS_AS(apply(c, CompiledPatch(scheme.edges, c), o), ValueError);
}
