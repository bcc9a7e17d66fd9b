// Patches whose right-hand side lists new cells that cut the matched ones
// (Loop subdivision, cell division) lower to the IR's splits, and run as the
// catalogue's hand-built patches do.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/lang/run.hpp"
#include "topocoll/models/patches.hpp"
#include "topocoll/models/subdivision.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::lang;

namespace {

std::string example(const char* name) {
  return std::string(TOPOCOLL_EXAMPLES) + "/" + name;
}

/// The program's globals after a run, silently.
Runner ran(const Program& program) {
  RunOptions o;
  o.print = [](std::string_view) {};
  o.threads = 2;
  Runner r(program, o);
  r.run();
  return r;
}

/// The vertex positions, sorted (rounded to 1e-9 for the order only).
std::vector<std::array<double, 3>> sorted_positions(const Complex& c) {
  std::vector<std::array<double, 3>> out;
  const auto x = c.fields(0).get("px").values<double>(), y = c.fields(0).get("py").values<double>(),
             z = c.fields(0).get("pz").values<double>();
  for (std::size_t v = 0; v < x.size(); ++v) out.push_back({x[v], y[v], z[v]});
  auto key = [](const std::array<double, 3>& p) {
    return std::array<double, 3>{std::round(p[0] * 1e9), std::round(p[1] * 1e9), std::round(p[2] * 1e9)};
  };
  std::sort(out.begin(), out.end(), [&](const auto& a, const auto& b) { return key(a) < key(b); });
  return out;
}

/// The largest coordinate difference between two sorted position lists.
double largest_difference(const std::vector<std::array<double, 3>>& a,
                          const std::vector<std::array<double, 3>>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(a[k][i] - b[k][i]));
  return worst;
}

std::vector<CellId> counts(const Complex& c) {
  std::vector<CellId> out;
  for (int d = 0; d <= c.dimension(); ++d) out.push_back(c.count(d));
  return out;
}

std::string error_of(const std::string& text) {
  try {
    (void)compile(text, "refine.mgs");
  } catch (const SyntaxError& e) {
    return e.what();
  }
  FAIL("no error for: " << text);
  return {};
}

}  // namespace

TEST_CASE("Loop subdivision as MGS text gives the catalogue's mesh, vertex for vertex") {
  Runner r = ran(load(example("loop_subdivision.mgs")));
  Complex& text = r.collection("sphere");
  Complex built = icosahedron();
  models::refine(built, models::loop_subdivision(), 2, 2);
  CHECK(text.is_valid());
  CHECK(counts(text) == std::vector<CellId>{162, 480, 320});
  CHECK(counts(text) == counts(built));
  CHECK(text.betti() == std::vector<CellId>{1, 0, 1});
  // The same stencils; the folds may sum the neighbours in another order.
  CHECK(largest_difference(sorted_positions(text), sorted_positions(built)) < 1e-12);
}

TEST_CASE("the subdivision patches lower to split_edge and partition") {
  const Program p = load(example("loop_subdivision.mgs"));
  REQUIRE(p.patch("edge_points"));
  const auto& edges = *p.patch("edge_points");
  REQUIRE(edges.rhs.size() == 1);
  CHECK(edges.rhs[0].kind == rewrite::PatchOp::Kind::split_edge);
  REQUIRE(p.patch("four_triangles"));
  const auto& faces = *p.patch("four_triangles");
  REQUIRE(faces.rhs.size() == 1);
  CHECK(faces.rhs[0].kind == rewrite::PatchOp::Kind::partition);
  CHECK(faces.rhs[0].polygons.size() == 4);
  CHECK(faces.rhs[0].polygons[3] == std::vector<std::string>{"x", "y", "z"});
}

TEST_CASE("cell division as MGS text cuts a cube as the catalogue's division does") {
  const Program p = load(example("cell_division.mgs"));
  REQUIRE(p.patch("divide"));
  const auto& d = *p.patch("divide");
  std::vector<rewrite::PatchOp::Kind> kinds;
  for (const auto& op : d.rhs) kinds.push_back(op.kind);
  CHECK(std::count(kinds.begin(), kinds.end(), rewrite::PatchOp::Kind::split_edge) == 4);
  CHECK(std::count(kinds.begin(), kinds.end(), rewrite::PatchOp::Kind::split_face) == 4);
  CHECK(std::count(kinds.begin(), kinds.end(), rewrite::PatchOp::Kind::split_volume) == 1);

  Runner r = ran(p);
  Complex& text = r.collection("tissue");
  CHECK(text.is_valid());
  CHECK(counts(text) == std::vector<CellId>{24, 44, 26, 5});
  CHECK(text.betti() == std::vector<CellId>{1, 0, 0, 0});

  // One division of the middle cube, from text and from the catalogue.
  auto flagged = [] {
    Complex c = sheet(3, 1);
    c.fields(3).add("divide", FieldType::boolean());
    for (CellId k = 0; k < 3; ++k) c.values().set(3, k, "divide", k == 1);
    return c;
  };
  Complex a = flagged(), b = flagged();
  topocoll::apply(a, rewrite::CompiledPatch(d, a), {});
  topocoll::apply(b, rewrite::CompiledPatch(models::division(), b), {});
  CHECK(a.is_valid());
  CHECK(counts(a) == std::vector<CellId>{20, 36, 21, 4});
  CHECK(counts(a) == counts(b));
  CHECK(largest_difference(sorted_positions(a), sorted_positions(b)) == 0.0);
}

TEST_CASE("refining right-hand sides that topocoll cannot read as splits are errors at their place") {
  const std::string edge_head = "patch p = { e:[dim=1] ~a:[dim=0] < e > ~b:[dim=0] =>\n";
  // A new vertex that no split makes.
  CHECK_THAT(error_of(edge_head + "  `m:[dim=0, {px = 0.0}] `h:[dim=1, faces=(a, `m)] };;"),
             Catch::Contains("refine.mgs:2:") && Catch::Contains("made by no split"));
  // The halves of one edge with different values.
  CHECK_THAT(error_of("record E = {k};;\n" + edge_head +
                      "  `m:[dim=0, {px = 0.0}] `h1:[dim=1, faces=(a, `m), {k = 1.0}] "
                      "`h2:[dim=1, faces=(`m, b), {k = 2.0}] };;"),
             Catch::Contains("take one value"));
  // A matched cell without ~ that nothing replaces.
  CHECK_THAT(error_of("patch p = { e:[dim=1] a:[dim=0] < e > ~b:[dim=0] =>\n"
                      "  `m:[dim=0, {px = 0.0}] `h1:[dim=1, faces=(a, `m)] `h2:[dim=1, faces=(`m, b)] };;"),
             Catch::Contains("'a' is matched without ~"));
  // An edge with three ends, a face whose edges do not close.
  CHECK_THAT(error_of(edge_head + "  `m:[dim=0] `h:[dim=1, faces=(a, `m, b)] };;"),
             Catch::Contains("an edge has its two vertices"));
  CHECK_THAT(
      error_of("patch p = { ~a:[dim=0] < ~e:[dim=1] > ~b:[dim=0] < ~g:[dim=1] > ~c:[dim=0] =>\n"
               "  `x:[dim=1, faces=(a, c)] `t:[dim=2, faces=(e, `x, g)] `u:[dim=2, faces=(e, g, e)] };;"),
      Catch::Contains("new 2-cell `u"));
  // Faces of a new cell that are not cells of the patch.
  CHECK_THAT(error_of(edge_head + "  `m:[dim=0] `h1:[dim=1, faces=(a, `q)] };;"),
             Catch::Contains("'q' is neither a clause nor a new cell"));
}
