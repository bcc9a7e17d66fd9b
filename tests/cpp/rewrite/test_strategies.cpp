// Strategies (maximal-parallel, sequential, Gillespie), fixpoints, loops mixing
// strategies, function right-hand sides, and what happens on errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
using Catch::Matchers::Contains;

namespace {

Complex line_of(CellId n, const char* symbol) {
  Complex c = line(n);
  c.fields(0).add("value", FieldType::symbol());
  const Symbol s = c.values().symbols().intern(symbol);
  for (CellId v = 0; v < n; ++v) c.values().set(0, v, "value", s);
  return c;
}

/// 'a => 'b (one element), or 'a, 'a => 'b, 'b (pairs).
Transformation a_to_b(int elements, double rate = 1.0) {
  Transformation t;
  t.name = "a_to_b";
  t.n = 0;
  t.p = 1;
  Rule r;
  r.rate = rate;
  for (int k = 0; k < elements; ++k) {
    r.pattern.push_back(sym("a"));
    r.replacement.push_back(Replacement::value(symbol("b")));
  }
  t.rules = {r};
  return t;
}

std::vector<std::string> symbols_of(const Complex& c) {
  std::vector<std::string> out;
  for (CellId v = 0; v < c.count(0); ++v)
    out.push_back(c.values().symbols().name(std::get<Symbol>(c.values().get(0, v, "value"))));
  return out;
}

std::size_t count_of(const Complex& c, const std::string& s) {
  const auto all = symbols_of(c);
  return static_cast<std::size_t>(std::count(all.begin(), all.end(), s));
}

}  // namespace

TEST_CASE("maximal_parallel: a maximal set of disjoint matches, ties broken by the seed") {
  Complex c = line_of(30, "a");
  const CompiledTransformation pairs(a_to_b(2), c);
  ApplyOptions o;
  o.seed = 5;
  const ApplyResult r = apply(c, pairs, o);
  // Disjoint: each rewritten pair turned two 'a into 'b; maximal: no two adjacent 'a remain.
  REQUIRE(count_of(c, "b") == static_cast<std::size_t>(2 * r.applied[0]));
  const auto s = symbols_of(c);
  for (std::size_t v = 0; v + 1 < s.size(); ++v) REQUIRE_FALSE((s[v] == "a" && s[v + 1] == "a"));
  // The same seed gives the same set, another seed another (for this line, surely).
  Complex same = line_of(30, "a"), other = line_of(30, "a");
  apply(same, pairs, o);
  REQUIRE(symbols_of(same) == s);
  bool differs = false;
  for (std::uint64_t seed = 6; seed < 12 && !differs; ++seed) {
    Complex x = line_of(30, "a");
    o.seed = seed;
    apply(x, pairs, o);
    differs = symbols_of(x) != s;
  }
  REQUIRE(differs);
}

TEST_CASE("maximal_parallel: rules in textual order, a consumed cell serves one match") {
  // 'a, 'a => 'x, 'x first; then 'a => 'y on what is left.
  Complex c = line_of(7, "a");
  Transformation t = a_to_b(2);
  t.rules[0].replacement = {Replacement::value(symbol("x")), Replacement::value(symbol("x"))};
  Rule single;
  single.pattern = {sym("a")};
  single.replacement = {Replacement::value(symbol("y"))};
  t.rules.push_back(single);
  const ApplyResult r = apply(c, CompiledTransformation(t, c));
  REQUIRE(count_of(c, "x") == static_cast<std::size_t>(2 * r.applied[0]));
  REQUIRE(count_of(c, "y") == static_cast<std::size_t>(r.applied[1]));
  REQUIRE(count_of(c, "a") == 0);
  REQUIRE(r.applied[0] >= 2);  // a maximal matching of a 7-path has 2 or 3 pairs
  REQUIRE(r.applied[0] <= 3);
}

TEST_CASE("results are identical for any number of threads") {
  auto run = [](int threads) {
    Complex c = grid(200, 150);
    c.fields(2).add("u", FieldType::float64());
    auto u = c.field(2, "u").values<double>();
    for (std::size_t f = 0; f < u.size(); ++f) u[f] = static_cast<double>((f * 31) % 17);
    Transformation t;
    t.n = 2;
    t.p = 1;
    Rule r;
    r.pattern = {any("x"), any("y")};
    r.guard = gt(field(0, "u"), field(1, "u"));
    r.replacement = {Replacement::fuse_with({{"u", 0.5 * (field(0, "u") + field(1, "u"))}}),
                     Replacement::fuse_with({{"u", 0.5 * (field(0, "u") + field(1, "u"))}})};
    t.rules = {r};
    const CompiledTransformation compiled(t, c);
    ApplyOptions o;
    o.iterations = 5;
    o.seed = 3;
    o.threads = threads;
    apply(c, compiled, o);
    auto out = c.field(2, "u").values<const double>();
    return std::vector<double>(out.begin(), out.end());
  };
  const auto one = run(1);
  REQUIRE(one == run(2));
  REQUIRE(one == run(3));
}

TEST_CASE("sequential: one match per step, chosen by the seed") {
  Complex c = line_of(50, "a");
  const CompiledTransformation t(a_to_b(1), c);
  ApplyOptions o;
  o.strategy = Strategy::sequential;
  o.iterations = 10;
  o.seed = 1;
  const ApplyResult r = apply(c, t, o);
  REQUIRE(r.steps == 10);
  REQUIRE(r.applied[0] == 10);
  REQUIRE(count_of(c, "b") == 10);
  Complex d = line_of(50, "a");
  o.seed = 2;
  apply(d, t, o);
  REQUIRE(count_of(d, "b") == 10);
  REQUIRE(symbols_of(c) != symbols_of(d));
  // Uniform choice: over many seeds, each of 5 cells is picked about a fifth of the time.
  std::vector<int> picked(5, 0);
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    Complex e = line_of(5, "a");
    ApplyOptions one;
    one.strategy = Strategy::sequential;
    one.seed = seed;
    apply(e, t, one);
    const auto s = symbols_of(e);
    ++picked[static_cast<std::size_t>(std::find(s.begin(), s.end(), "b") - s.begin())];
  }
  for (int n : picked) REQUIRE(std::abs(n - 400) < 80);  // 4.5 sigma
}

TEST_CASE("gillespie: exponential waiting times with propensity rate x matches") {
  // N cells decay a -> b at rate k: the time to convert all is sum 1/(k i), i = 1..N.
  const int n = 20;
  const double k = 2.0;
  double expected = 0, variance = 0;
  for (int i = 1; i <= n; ++i) {
    expected += 1 / (k * i);
    variance += 1 / (k * i * k * i);
  }
  const int runs = 400;
  double mean = 0;
  for (int s = 0; s < runs; ++s) {
    Complex c = line_of(n, "a");
    const CompiledTransformation t(a_to_b(1, k), c);
    ApplyOptions o;
    o.strategy = Strategy::gillespie;
    o.iterations = 1000;
    o.until_fixpoint = true;
    o.seed = static_cast<std::uint64_t>(s);
    const ApplyResult r = apply(c, t, o);
    REQUIRE(r.applied[0] == n);
    REQUIRE(r.fixpoint);
    REQUIRE(r.steps == n + 1);  // the last step finds nothing
    mean += r.time / runs;
  }
  REQUIRE(std::abs(mean - expected) < 5 * std::sqrt(variance / runs));
}

TEST_CASE("gillespie: rules fire in proportion to rate x matches") {
  Transformation t;
  t.n = 0;
  t.p = 1;
  Rule fast, slow;
  fast.pattern = slow.pattern = {sym("a")};
  fast.replacement = {Replacement::value(symbol("a"))};
  slow.replacement = {Replacement::value(symbol("a"))};
  fast.rate = 3.0;
  slow.rate = 1.0;
  t.rules = {fast, slow};
  Complex c = line_of(10, "a");
  const CompiledTransformation compiled(t, c);
  ApplyOptions o;
  o.strategy = Strategy::gillespie;
  o.iterations = 4000;
  const ApplyResult r = apply(c, compiled, o);
  REQUIRE(r.applied[0] + r.applied[1] == 4000);
  REQUIRE(std::abs(static_cast<double>(r.applied[0]) / 4000 - 0.75) < 0.035);  // 5 sigma
  // Mean waiting time 1 / (10 (3 + 1)).
  REQUIRE(r.time / 4000 == Approx(1.0 / 40).epsilon(0.08));
}

TEST_CASE("fixpoints and iteration caps") {
  Complex c = line_of(9, "a");
  const CompiledTransformation t(a_to_b(1), c);
  ApplyOptions o;
  o.iterations = 100;
  o.until_fixpoint = true;
  ApplyResult r = apply(c, t, o);
  REQUIRE(r.steps == 2);  // one step rewrites every cell; the next finds nothing
  REQUIRE(r.fixpoint);
  REQUIRE(r.applied[0] == 9);
  // Without until_fixpoint, the steps are all taken (at a fixpoint they change nothing).
  o.until_fixpoint = false;
  r = apply(c, t, o);
  REQUIRE(r.steps == 100);
  REQUIRE(r.fixpoint);
  REQUIRE(r.applied[0] == 0);
  // A cap reached before the fixpoint.
  Complex d = line_of(9, "a");
  o.strategy = Strategy::sequential;
  o.until_fixpoint = true;
  o.iterations = 4;
  r = apply(d, t, o);
  REQUIRE(r.steps == 4);
  REQUIRE_FALSE(r.fixpoint);
  REQUIRE(count_of(d, "b") == 4);
}

TEST_CASE("a loop mixes transformations with their own strategies, periods and actions") {
  // The token moves every step (maximal-parallel); every third step one 'cell at a
  // random place turns 'mark (sequential); an action counts the steps.
  Complex c = sheet(12, 1);
  c.fields(3).add("value", FieldType::symbol());
  for (CellId v = 0; v < 12; ++v) c.values().set(3, v, "value", c.values().symbols().intern("cell"));
  c.values().set(3, 0, "value", c.values().symbols().intern("back"));
  c.values().set(3, 1, "value", c.values().symbols().intern("token"));
  const CompiledTransformation token(models::token(), c);
  Transformation mark;
  mark.n = 3;
  mark.p = 2;
  Rule r;
  r.pattern = {sym("cell")};
  r.replacement = {Replacement::value(symbol("mark"))};
  mark.rules = {r};
  const CompiledTransformation marking(mark, c);
  ApplyOptions sequential;
  sequential.strategy = Strategy::sequential;
  sequential.seed = 9;
  std::vector<std::int64_t> seen;
  Loop loop(c);
  loop.add(token).add(marking, sequential, 3).add([&](Complex&, std::int64_t step) { seen.push_back(step); });
  const auto applied = loop.run(9);
  REQUIRE(loop.step() == 9);
  REQUIRE(seen == std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 6, 7, 8});
  REQUIRE(applied[1] == 3);  // steps 0, 3, 6
  REQUIRE(applied[0] >= 1);  // the token moved until a mark blocked it, or to the end
}

TEST_CASE("right-hand sides and guards as C++ functions") {
  Complex c = line(6);
  c.fields(0).add("u", FieldType::float64());
  for (CellId v = 0; v < 6; ++v) c.values().set(0, v, "u", static_cast<double>(v));
  Transformation t;
  t.n = 0;
  t.p = 1;
  Rule r;
  r.pattern = {any("x"), any("y")};
  r.guard_function = [](const Complex& self, std::span<const CellId> cells) {
    return std::get<double>(self.values().get(0, cells[0], "u")) + 1 ==
           std::get<double>(self.values().get(0, cells[1], "u"));
  };
  r.function = [](const Complex& self, std::span<const CellId> cells) {
    const double x = std::get<double>(self.values().get(0, cells[0], "u"));
    const double y = std::get<double>(self.values().get(0, cells[1], "u"));
    return std::vector<Record>{Record{{"u", y}, {"swapped", true}}, Record{{"u", x}}};
  };
  t.rules = {r};
  const CompiledTransformation compiled(t, c);
  REQUIRE_THAT(compiled.explain(), Contains("a function"));
  c.fields(0).add("swapped", FieldType::boolean(), false);
  const ApplyResult res = apply(c, compiled);
  // Pairs (v, v + 1) only: a maximal matching swaps 2 or 3 of them.
  REQUIRE(res.applied[0] >= 2);
  double sum = 0;
  for (double u : c.field(0, "u").values<const double>()) sum += u;
  REQUIRE(sum == 15.0);
  REQUIRE(c.field(0, "swapped").count_present() == static_cast<std::size_t>(res.applied[0]));
  // A function returning the wrong number of values is an error.
  t.rules[0].function = [](const Complex&, std::span<const CellId>) { return std::vector<Record>{Record{}}; };
  REQUIRE_THROWS_WITH(apply(c, CompiledTransformation(t, c)),
                      Contains("returned 1 values for a match of 2 cells"));
}

TEST_CASE("copy and record replacements") {
  Complex c = line(3);
  c.fields(0).add("u", FieldType::float64());
  c.fields(0).add("w", FieldType::float64());
  for (CellId v = 0; v < 3; ++v) {
    c.values().set(0, v, "u", 10.0 * static_cast<double>(v));
    c.values().set(0, v, "w", -1.0);
  }
  c.values().set(0, 0, "w", 7.0);
  // x/x.w > 0, y => {u = 1.0}, x : the record replaces y's value whole, x's value moves.
  Transformation t;
  t.n = 0;
  t.p = 1;
  Rule r;
  r.pattern = {such_that(gt(field(0, "w"), constant(0.0)), "x"), any("y")};
  r.replacement = {Replacement::new_record({{"u", constant(1.0)}}), Replacement::copy_of(0)};
  t.rules = {r};
  apply(c, CompiledTransformation(t, c));
  // A record replaces every field, the position included.
  REQUIRE(c.values().record(0, 0) == Record{{"u", 1.0}});
  REQUIRE(c.values().record(0, 1) == Record{{"px", 0.0}, {"u", 0.0}, {"w", 7.0}});
  REQUIRE(c.values().record(0, 2) == Record{{"px", 2.0}, {"u", 20.0}, {"w", -1.0}});
}

TEST_CASE("errors: parameters, missing fields, a failing progress callback") {
  Complex c = ring(8);
  c.fields(2).add("u", FieldType::float64(), false);
  const CompiledTransformation diffuse(models::diffusion(2, 1), c);
  ApplyOptions o;
  o.parameters = {{"rte", 0.1}};
  REQUIRE_THROWS_WITH(apply(c, diffuse, o), Contains("unknown parameter 'rte'") && Contains("rate"));
  o.parameters = {{"rate", true}};
  REQUIRE_THROWS_AS(apply(c, diffuse, o), TypeError);
  o.parameters = {{"rate", std::int64_t{0}}};  // an integer for a float parameter is accepted
  // u is absent everywhere: the replacement cannot be evaluated, and nothing is written.
  REQUIRE_THROWS_WITH(apply(c, diffuse, o), Contains("lacks a field the replacement reads"));
  REQUIRE(c.field(2, "u").count_present() == 0);
  for (CellId f = 0; f < 8; ++f) c.values().set(2, f, "u", 1.0);
  std::vector<std::int64_t> reports;
  o.iterations = 50;
  o.every = 10;
  o.progress = [&](std::int64_t done) {
    reports.push_back(done);
    if (done == 30) throw std::runtime_error("stop");
  };
  REQUIRE_THROWS_WITH(apply(c, diffuse, o), "stop");
  REQUIRE(reports == std::vector<std::int64_t>{10, 20, 30});
  o.iterations = -1;
  REQUIRE_THROWS_AS(apply(c, diffuse, o), ValueError);
  testing::require_valid(c, {16, 24, 8, 0});
}
