// Compiling patches: errors name the patch and the clause or operation; the plan and
// the matches.
#include <catch2/catch.hpp>

#include <string>

#include "topocoll/complex/builders.hpp"
#include "topocoll/core/error.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
using Catch::Matchers::Contains;

namespace {

Clause clause(std::string name, int dim) {
  Clause c;
  c.name = std::move(name);
  c.dim = dim;
  return c;
}

/// Curls sheet(nx, ny) onto the wedge so that its end faces x = 0 and x = nx meet.
void curl(Complex& c, CellId nx) {
  auto px = c.field(0, "px").values<double>(), py = c.field(0, "py").values<double>();
  auto pz = c.field(0, "pz").values<double>();
  for (CellId v = 0; v < c.count(0); ++v) {
    const auto w =
        wedge_position(std::lround(px[v]), std::lround(py[v]), static_cast<int>(std::lround(pz[v])), nx, 1.0);
    px[v] = w[0];
    py[v] = w[1];
    pz[v] = w[2];
  }
}

}  // namespace

TEST_CASE("patch compile: a name no clause binds") {
  Complex c = sheet(2, 1);
  Patch p;
  p.name = "bad";
  Clause f = clause("f", 2);
  f.vertices = {"a", "b", "c", "nobody"};
  p.clauses = {f, clause("a", 0), clause("b", 0), clause("c", 0)};
  REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("patch 'bad'") && Contains("clause 'f'") &&
                                               Contains("'nobody'") && Contains("not bound"));
  REQUIRE_THROWS_AS(CompiledPatch(p, c), KeyError);
  SECTION("in the right-hand side") {
    Patch q;
    q.name = "rhs";
    q.clauses = {clause("v", 3)};
    q.rhs = {remove_cell("w")};
    REQUIRE_THROWS_WITH(CompiledPatch(q, c), Contains("operation 1 (remove)") && Contains("'w'"));
  }
  SECTION("in an incidence") {
    Patch q;
    q.clauses = {clause("v", 3)};
    q.incidences = {{"f", "v"}};
    REQUIRE_THROWS_AS(CompiledPatch(q, c), KeyError);
  }
}

TEST_CASE("patch compile: incompatible dimensions") {
  Complex c = sheet(2, 1);
  SECTION("a < b with a not of a lower dimension") {
    Patch p;
    p.name = "dims";
    p.clauses = {clause("v", 3), clause("f", 2)};
    p.incidences = {{"v", "f"}};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c),
                        Contains("patch 'dims'") && Contains("v < f") && Contains("dimension"));
    REQUIRE_THROWS_AS(CompiledPatch(p, c), ValueError);
  }
  SECTION("a faces list of the wrong dimension") {
    Patch p;
    Clause f = clause("f", 2);
    f.faces = {"a", "b", "c"};
    p.clauses = {f, clause("a", 0), clause("b", 0), clause("c", 0)};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("clause 'f'") && Contains("1-cells"));
  }
  SECTION("a dimension the complex does not have") {
    Patch p;
    p.clauses = {clause("h", 4)};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("clause 0 'h'") && Contains("dim = 4"));
  }
}

TEST_CASE("patch compile: inconsistent right-hand sides") {
  Complex c = sheet(2, 1);
  SECTION("merging cells of different sizes") {
    Patch p;
    p.name = "sizes";
    Clause f = clause("f", 2), g = clause("g", 2);
    f.on_boundary = g.on_boundary = true;
    f.vertices = {"a", "b", "c", "d"};
    g.vertices = {"e", "h", "i"};
    p.clauses = {f, g};
    for (const char* v : {"a", "b", "c", "d", "e", "h", "i"}) p.clauses.push_back(clause(v, 0));
    p.rhs = {merge("f", "g")};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("operation 1 (merge)") && Contains("different sizes"));
  }
  SECTION("vertices and edges of a 2-cell that disagree in number") {
    Patch p;
    Clause f = clause("f", 2);
    f.vertices = {"a", "b", "c"};
    f.faces = {"x", "y", "z", "w"};
    p.clauses = {f};
    for (const char* v : {"a", "b", "c"}) p.clauses.push_back(clause(v, 0));
    for (const char* e : {"x", "y", "z", "w"}) p.clauses.push_back(clause(e, 1));
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("clause 'f'") && Contains("3 vertices and 4 edges"));
  }
  SECTION("an operation on a cell of the wrong dimension") {
    Patch p;
    p.clauses = {clause("v", 3)};
    p.rhs = {split_edge("v", "m")};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c),
                        Contains("operation 1 (split_edge)") && Contains("needs a 1-cell"));
  }
  SECTION("a polygon of two vertices") {
    Patch p;
    Clause f = clause("f", 2);
    f.vertices = {"a", "b", "c", "d"};
    p.clauses = {f, clause("a", 0), clause("b", 0), clause("c", 0), clause("d", 0)};
    p.rhs = {partition("f", {{"a", "b"}})};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("polygon 0 has 2 vertices"));
  }
  SECTION("a name made twice") {
    Patch p;
    p.clauses = {clause("e", 1)};
    p.rhs = {split_edge("e", "e")};
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("'e' is already bound"));
  }
  SECTION("merging cells not marked on the boundary") {
    Patch p = models::surgery(3, 0.05);
    for (auto& k : p.clauses) k.on_boundary = false;
    REQUIRE_THROWS_WITH(CompiledPatch(p, c), Contains("on the boundary"));
  }
}

TEST_CASE("patch compile: explain shows the clauses, the plan and the operations") {
  Complex c = sheet(20, 2);
  curl(c, 20);
  const CompiledPatch s(models::surgery(3, 0.05), c);
  const std::string plan = s.explain(c);
  INFO(plan);
  REQUIRE_THAT(plan, Contains("surgery") && Contains("f1") && Contains("near") && Contains("merge"));
}

TEST_CASE("patch match: the surgery finds the facing end faces of the curled sheet, in any thread count") {
  Complex c = sheet(20, 2);
  const CompiledPatch flat(models::surgery(3, 0.05), c);
  REQUIRE(flat.match(c, {}, 1).size() == 0);
  curl(c, 20);
  const CompiledPatch s(models::surgery(3, 0.05), c);
  const PatchMatches one = s.match(c, {}, 1), two = s.match(c, {}, 2);
  // 2 pairs of facing faces x 2 orders x 4 starting vertices x 2 directions around
  // f1, each with the one rotation of f2's list that pairs every vertex with its
  // partner (the scheduler's conflict resolution keeps one per pair).
  REQUIRE(one.size() == 32);
  REQUIRE(one.cells == two.cells);
  for (std::size_t m = 0; m < one.size(); ++m) {
    const auto cells = one.match(m);
    REQUIRE(cells[0] != cells[1]);
  }
}
