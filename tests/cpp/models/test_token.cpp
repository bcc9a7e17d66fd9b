// The paper's token transformation: a token runs along a row of volumes, turning
// back at the ends of an open sheet and going round a closed ring.
#include <catch2/catch.hpp>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;

namespace {

// trans <3,2> token = { 'back, 'token, 'cell => 'cell, 'back, 'token;
//                       'back, 'token => 'token, 'back; }
Transformation token_transformation() {
  Transformation t;
  t.name = "token";
  t.n = 3;
  t.p = 2;
  Rule move;
  move.name = "move";
  move.pattern = {sym("back"), sym("token"), sym("cell")};
  move.replacement = {Replacement::value(symbol("cell")), Replacement::value(symbol("back")),
                      Replacement::value(symbol("token"))};
  Rule turn;
  turn.name = "turn";
  turn.pattern = {sym("back"), sym("token")};
  turn.replacement = {Replacement::value(symbol("token")), Replacement::value(symbol("back"))};
  t.rules = {move, turn};
  return t;
}

// Volume (i, j) of sheet(nx, ny) has id i ny + j. Row j = 0 is the track ('cell),
// the other rows are 'wall, so the token runs straight.
void lay_track(Complex& c, CellId nx, CellId ny, CellId back, CellId token) {
  c.fields(3).add("value", FieldType::symbol());
  for (CellId i = 0; i < nx; ++i)
    for (CellId j = 0; j < ny; ++j)
      c.values().set(3, i * ny + j, "value", c.values().symbols().intern(j == 0 ? "cell" : "wall"));
  c.values().set(3, back * ny, "value", c.values().symbols().intern("back"));
  c.values().set(3, token * ny, "value", c.values().symbols().intern("token"));
}

std::string at(const Complex& c, CellId cell) {
  return c.values().symbols().name(std::get<Symbol>(c.values().get(3, cell, "value")));
}

CellId find(const Complex& c, const char* what) {
  CellId found = -1;
  for (CellId v = 0; v < c.count(3); ++v)
    if (at(c, v) == what) {
      REQUIRE(found == -1);
      found = v;
    }
  return found;
}

}  // namespace

TEST_CASE("token runs to the end of the open 20x2 sheet and comes back") {
  const CellId nx = 20, ny = 2;
  Complex c = sheet(nx, ny);
  lay_track(c, nx, ny, 0, 1);
  const CompiledTransformation t(token_transformation(), c);
  // Reference: the token's column i and its direction, stepped by hand.
  CellId pos = 1, dir = +1;
  for (int step = 1; step <= 60; ++step) {
    const ApplyResult r = apply(c, t);
    REQUIRE(r.steps == 1);
    if (pos + dir < 0 || pos + dir >= nx) {
      // No cell ahead: the token turns (rule 2), swapping with 'back.
      REQUIRE(r.applied == std::vector<std::int64_t>{0, 1});
      pos -= dir;
      dir = -dir;
    } else {
      REQUIRE(r.applied == std::vector<std::int64_t>{1, 0});
      pos += dir;
    }
    INFO("step " << step);
    REQUIRE(find(c, "token") == pos * ny);
    REQUIRE(find(c, "back") == (pos - dir) * ny);
    REQUIRE(c.values().table(3).get("value").count_present() == static_cast<std::size_t>(nx * ny));
  }
  // A round trip takes 38 steps (18 out, a turn, 18 back, a turn); 22 more steps:
  // 18 out to column 19, a turn to 18, then 3 back.
  REQUIRE(pos == 15);
  testing::require_valid(c, {126, 267, 182, 40});
}

TEST_CASE("token keeps going round the closed ring") {
  const CellId n = 12, ny = 2;
  Complex c = closed_ring_of_cubes(n, ny);
  lay_track(c, n, ny, n - 1, 0);  // 'back behind the token across the seam
  const CompiledTransformation t(token_transformation(), c);
  for (int step = 1; step <= 3 * n + 5; ++step) {
    const ApplyResult r = apply(c, t);
    REQUIRE(r.applied == std::vector<std::int64_t>{1, 0});
    REQUIRE(find(c, "token") == (step % n) * ny);
    REQUIRE(find(c, "back") == ((step + n - 1) % n) * ny);
  }
}

TEST_CASE("token: iterations in one call equal calls of one step, and the plan anchors on the index") {
  Complex a = sheet(20, 2), b = sheet(20, 2);
  lay_track(a, 20, 2, 0, 1);
  lay_track(b, 20, 2, 0, 1);
  const CompiledTransformation ta(token_transformation(), a), tb(token_transformation(), b);
  ApplyOptions o;
  o.iterations = 45;
  const ApplyResult r = apply(a, ta, o);
  REQUIRE(r.steps == 45);
  REQUIRE(r.applied[0] + r.applied[1] == 45);
  for (int k = 0; k < 45; ++k) apply(b, tb);
  REQUIRE(find(a, "token") == find(b, "token"));
  const std::string plan = ta.explain();
  INFO(plan);
  REQUIRE(plan.find("symbol index") != std::string::npos);
}
