// What patterns match: paths of distinct p-neighbours, tests, guards, record
// types, repetition, the symbol-index anchor, thread independence.
#include <catch2/catch.hpp>

#include <set>

#include "topocoll/complex/builders.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;

namespace {

Transformation paths(int n, int p, std::vector<Element> pattern) {
  Transformation t;
  t.name = "paths";
  t.n = n;
  t.p = p;
  Rule r;
  r.pattern = pattern;
  r.replacement.assign(pattern.size(), Replacement::keep_value());
  t.rules = {r};
  return t;
}

std::set<std::vector<Index>> all_matches(const MatchSet& m) {
  std::set<std::vector<Index>> out;
  for (std::size_t i = 0; i < m.size(); ++i) out.emplace(m.match(i).begin(), m.match(i).end());
  REQUIRE(out.size() == m.size());  // no match is found twice
  return out;
}

MatchSet match(Complex& c, const CompiledTransformation& t, int threads = 1,
               std::span<const std::uint8_t> consumed = {}) {
  return t.match(c, 0, consumed, {}, threads);
}

void set_symbols(Complex& c, int d, const std::vector<const char*>& names) {
  if (!c.fields(d).contains("value")) c.fields(d).add("value", FieldType::symbol());
  for (std::size_t i = 0; i < names.size(); ++i)
    c.values().set(d, static_cast<CellId>(i), "value", c.values().symbols().intern(names[i]));
}

}  // namespace

TEST_CASE("a path never visits a cell twice") {
  Complex c = ring(3);  // three faces, each the 1-neighbour of the other two
  const CompiledTransformation three(paths(2, 1, {any(), any(), any()}), c);
  const CompiledTransformation four(paths(2, 1, {any(), any(), any(), any()}), c);
  const auto m3 = all_matches(match(c, three));
  REQUIRE(m3.size() == 6);  // 3 starts x 2 directions
  for (const auto& path : m3) REQUIRE(std::set<Index>(path.begin(), path.end()).size() == 3);
  REQUIRE(match(c, four).size() == 0);
}

TEST_CASE("pairs of p-neighbours, in both orders") {
  Complex c = line(5);
  const CompiledTransformation pairs(paths(0, 1, {any(), any()}), c);
  REQUIRE(all_matches(match(c, pairs)) ==
          std::set<std::vector<Index>>{{0, 1}, {1, 0}, {1, 2}, {2, 1}, {2, 3}, {3, 2}, {3, 4}, {4, 3}});
  // Consumed cells are skipped.
  const std::vector<std::uint8_t> consumed{0, 0, 1, 0, 0};
  REQUIRE(all_matches(match(c, pairs, 1, consumed)) ==
          std::set<std::vector<Index>>{{0, 1}, {1, 0}, {3, 4}, {4, 3}});
}

TEST_CASE("tests, guards and record types select matches") {
  Complex c = line(6);
  c.fields(0).add("u", FieldType::float64(), false);
  const std::vector<double> u{3, 1, 4, 1, 5, 9};
  for (CellId v = 0; v < 5; ++v)
    c.values().set(0, v, "u", u[static_cast<std::size_t>(v)]);  // vertex 5 has no u
  // x / x.u > 2, y  with the guard x.u < y.u
  Transformation t = paths(0, 1, {such_that(gt(field(0, "u"), constant(2.0)), "x"), any("y")});
  t.rules[0].guard = lt(field(0, "u"), field(1, "u"));
  const CompiledTransformation tested(t, c);
  // x.u > 2 holds on 0 (3), 2 (4), 4 (5); x.u < y.u then keeps 2 -> ? (neighbours 1, 3: u = 1) no; 0 -> 1 no;
  // 4 -> 3 (1) no, 4 -> 5 (absent: the guard cannot be evaluated, no match).
  REQUIRE(match(c, tested).size() == 0);
  t.rules[0].guard = gt(field(0, "u"), field(1, "u"));
  REQUIRE(all_matches(match(c, CompiledTransformation(t, c))) ==
          std::set<std::vector<Index>>{{0, 1}, {2, 1}, {2, 3}, {4, 3}});
  // A record type needs all its fields present.
  c.values().record_types().declare(RecordType{"Weighted", {{"u", FieldType::float64()}}});
  const CompiledTransformation typed_pairs(paths(0, 1, {typed("Weighted"), typed("Weighted")}), c);
  const auto m = all_matches(match(c, typed_pairs));
  REQUIRE(m.size() == 8);  // the 4 edges among vertices 0..4, both ways
  REQUIRE(m.count({4, 5}) == 0);
}

TEST_CASE("repetition: x+ and x* take runs greedily") {
  Complex c = line(7);
  set_symbols(c, 0, {"a", "b", "b", "b", "c", "a", "c"});
  Element b = repeated(sym("b"), 1);
  const CompiledTransformation plus(paths(0, 1, {sym("a"), b, sym("c")}), c);
  const MatchSet m = match(c, plus);
  REQUIRE(all_matches(m) == std::set<std::vector<Index>>{{0, 1, 2, 3, 4}});
  // The bounds split the path by element: a = [0], b+ = [1, 2, 3], c = [4].
  REQUIRE(m.bounds == std::vector<std::int64_t>{0, 1, 4, 5});
  Element star = repeated(sym("b"), 0);
  const CompiledTransformation starred(paths(0, 1, {sym("a"), star, sym("c")}), c);
  REQUIRE(all_matches(match(c, starred)) == std::set<std::vector<Index>>{{0, 1, 2, 3, 4}, {5, 4}, {5, 6}});
  // A bounded run: at most 2 b's cannot reach the c.
  const CompiledTransformation two(paths(0, 1, {sym("a"), repeated(sym("b"), 1, 2), sym("c")}), c);
  REQUIRE(match(c, two).size() == 0);
}

TEST_CASE("symbol anchors come from the index, which follows writes") {
  Complex c = sheet(20, 2);
  c.fields(3).add("value", FieldType::symbol());
  const Symbol cell = c.values().symbols().intern("cell"), tok = c.values().symbols().intern("token");
  for (CellId v = 0; v < c.count(3); ++v) c.values().set(3, v, "value", cell);
  c.values().set(3, 7, "value", tok);
  const CompiledTransformation t(paths(3, 2, {sym("token"), sym("cell")}), c);
  REQUIRE(all_matches(match(c, t)) == std::set<std::vector<Index>>{{7, 5}, {7, 9}, {7, 6}});
  // A write through the values API (not a transformation) is seen: the index is rebuilt.
  c.values().set(3, 7, "value", cell);
  c.values().set(3, 0, "value", tok);
  REQUIRE(all_matches(match(c, t)) == std::set<std::vector<Index>>{{0, 1}, {0, 2}});
  REQUIRE(c.field(3, "value").symbol_index().count(tok.id) == 1);
  REQUIRE(c.field(3, "value").symbol_index().count(cell.id) == 39);
}

TEST_CASE("matches do not depend on the number of threads") {
  Complex c = grid(120, 90);
  c.fields(2).add("u", FieldType::float64());
  auto u = c.field(2, "u").values<double>();
  for (std::size_t f = 0; f < u.size(); ++f) u[f] = static_cast<double>((f * 7919) % 101);
  Transformation t = paths(2, 1, {such_that(lt(field(0, "u"), constant(50.0))), any(), any()});
  t.rules[0].guard = gt(field(2, "u"), field(0, "u"));
  const CompiledTransformation compiled(t, c);
  const MatchSet one = match(c, compiled, 1), two = match(c, compiled, 2);
  REQUIRE(one.size() > 10000);
  REQUIRE(one.cells == two.cells);
  REQUIRE(one.offsets == two.offsets);
  REQUIRE(one.bounds == two.bounds);
}

TEST_CASE("present() tests whether a value is there; cells order by id") {
  Complex c = line(6);
  c.fields(0).add("u", FieldType::float64(), false);
  for (CellId v = 0; v < 6; v += 2) c.values().set(0, v, "u", 1.0);  // u absent on 1, 3, 5
  // x, y with y's u absent: reading y.u would fail the match, present(y.u) does not.
  const auto empty_right = paths(0, 1, {any("x"), such_that(negation(present(1, "u")), "y")});
  std::set<std::vector<Index>> want;
  for (Index v = 0; v < 6; v += 2)
    for (Index w : {v - 1, v + 1})
      if (w >= 0 && w < 6) want.insert({v, w});
  // Odd-to-odd pairs are never neighbours, so only even-to-odd pairs remain.
  CHECK(all_matches(match(c, CompiledTransformation(empty_right, c))) == want);
  // A field the cells do not have is absent everywhere.
  const auto no_field = paths(0, 1, {such_that(present(0, "nope"), "x")});
  CHECK(match(c, CompiledTransformation(no_field, c)).size() == 0);
  // Left to right: x's id below y's.
  Transformation rightwards = paths(0, 1, {any("x"), any("y")});
  rightwards.rules[0].guard = lt(cell(0), cell(1));
  const auto ordered = all_matches(match(c, CompiledTransformation(rightwards, c)));
  CHECK(ordered.size() == 5);
  for (const auto& m : ordered) CHECK(m[0] + 1 == m[1]);
}

TEST_CASE("a replacement makes fields absent (<undef>) and the values around it stay") {
  Complex c = line(4);
  c.fields(0).add("u", FieldType::float64());
  c.fields(0).add("s", FieldType::symbol());
  for (CellId v = 0; v < 4; ++v) {
    c.values().set(0, v, "u", static_cast<double>(v));
    c.values().set(0, v, "s", c.values().symbols().intern("a"));
  }
  Transformation t = paths(0, 1, {such_that(gt(field(0, "u"), constant(1.5)), "x")});
  Replacement r = Replacement::fuse_with({});
  r.absent = {"u", "s", "missing"};
  t.rules[0].replacement = {r};
  CHECK(apply(c, CompiledTransformation(t, c)).applied[0] == 2);
  for (CellId v = 0; v < 4; ++v) {
    CHECK(c.fields(0).get("u").present(static_cast<std::size_t>(v)) == (v < 2));
    CHECK(c.fields(0).get("s").present(static_cast<std::size_t>(v)) == (v < 2));
  }
  CHECK(!c.fields(0).contains("missing"));
  CHECK(c.is_valid());
}
