// The evaluator's ways of running folds give the results of the sequential
// definition, bit for bit: flat (terms over the visited cells laid out flat),
// shared per cell (terms evaluated once per visited cell), and the wavefront.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "rewrite/compile/compiled_rule.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
namespace pd = topocoll::rewrite::detail;

namespace {

Complex noisy_grid() {
  Complex c = grid(37, 23);
  c.fields(2).add("u", FieldType::float64());
  auto u = c.field(2, "u").values<double>();
  for (std::size_t f = 0; f < u.size(); ++f)
    u[f] = std::sin(0.7 * static_cast<double>(f)) * 1e3 + 1e-7 * static_cast<double>(f % 13);
  return c;
}

/// x => x + {s = fold(step)} over the 2-cells of a grid, through vertices.
Transformation summing(Expr step) {
  Transformation t;
  t.name = "sum";
  t.n = 2;
  t.p = 0;
  Rule r;
  r.pattern = {any("x")};
  r.replacement = {Replacement::fuse_with(
      {{"s", fold_result(fold(FoldOver::neighbors, 0, {"s"}, {constant(0.25)}, {std::move(step)}), "s")}})};
  t.rules = {r};
  return t;
}

std::vector<double> run(Complex& c, const Transformation& t) {
  apply(c, CompiledTransformation(t, c));
  auto s = c.field(2, "s").values<const double>();
  return {s.begin(), s.end()};
}

/// The fold computed by hand, in the order of the definition.
std::vector<double> by_hand(const Complex& c) {
  auto u = c.field(2, "u").values<const double>();
  std::vector<double> out;
  for (CellId f = 0; f < c.count(2); ++f) {
    double acc = 0.25;
    for (Index g : c.neighbors(2, f, 0))
      acc = acc + (u[static_cast<std::size_t>(g)] - u[static_cast<std::size_t>(f)]);
    out.push_back(acc);
  }
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST_CASE("flat and wavefront folds equal the sequential definition bit for bit") {
  Complex c = noisy_grid();
  const Expr term = item_field("u") - field(0, "u");
  const auto expected = by_hand(c);
  // acc + term: a flat fold.
  Complex a = noisy_grid();
  REQUIRE(same_bits(run(a, summing(accumulator("s") + term)), expected));
  // (acc + term) * 1.0 is not recognised as flat: the wavefront, same numbers.
  Complex b = noisy_grid();
  REQUIRE(same_bits(run(b, summing((accumulator("s") + term) * 1.0)), expected));
  // if c then acc - x else acc + y is flat too (acc + (if c then -x else y)).
  Complex d = noisy_grid();
  const Expr cond = gt(item_field("u"), constant(0.0));
  const auto flat = run(d, summing(select(cond, accumulator("s") - term, accumulator("s") + term)));
  Complex e = noisy_grid();
  const auto wave =
      run(e, summing(select(cond, (accumulator("s") - term) * 1.0, (accumulator("s") + term) * 1.0)));
  REQUIRE(same_bits(flat, wave));
}

TEST_CASE("terms shared per visited cell equal terms evaluated per row") {
  // A term of the visited cell only (item.u * item.u) over every cell is evaluated
  // once per cell; over a few rows, per row. Both against the definition.
  Complex c = noisy_grid();
  Transformation t = summing(accumulator("s") + item_field("u") * item_field("u"));
  CompiledTransformation compiled(t, c);
  const pd::CompiledRule& rule = compiled.rule(0);
  const pd::Node* value = rule.replacements[0].assignments[0].value;
  pd::Binding b = pd::bind(compiled.program(), c, std::map<std::string, Value>{}, 2, 0);
  const auto folds = pd::item_only_folds(std::span<const pd::Node* const>(&value, 1));
  REQUIRE(folds.size() == 1);
  const pd::ItemTerms shared = pd::evaluate_item_terms(b, folds[0], 2);
  std::vector<Index> rows(static_cast<std::size_t>(c.count(2)));
  for (std::size_t i = 0; i < rows.size(); ++i)
    rows[i] = static_cast<Index>((i * 7) % rows.size());  // not a scan
  const Index* cols[1] = {rows.data()};
  pd::Evaluator per_row(b);
  per_row.reset(rows.size(), cols);
  const std::vector<double> plain = per_row.eval(value).f;
  b.item_terms.assign(b.nodes, nullptr);
  b.item_terms[static_cast<std::size_t>(folds[0]->id)] = &shared;
  pd::Evaluator with_shared(b);
  with_shared.reset(rows.size(), cols);
  const std::vector<double> reused = with_shared.eval(value).f;
  REQUIRE(same_bits(plain, reused));
  auto u = c.field(2, "u").values<const double>();
  for (std::size_t r = 0; r < rows.size(); r += 97) {
    double acc = 0.25;
    for (Index g : c.neighbors(2, rows[r], 0))
      acc = acc + u[static_cast<std::size_t>(g)] * u[static_cast<std::size_t>(g)];
    REQUIRE(plain[r] == acc);
  }
}

TEST_CASE("a fold reading a field its visited cell lacks is an error, in every way of running it") {
  for (bool all_rows : {true, false}) {
    Complex c = noisy_grid();
    c.fields(2).add("w", FieldType::float64(), false);
    for (CellId f = 0; f < c.count(2); ++f)
      if (f != 100) c.values().set(2, f, "w", 1.0);
    Transformation t = summing(accumulator("s") + item_field("w"));
    if (!all_rows) t.rules[0].pattern[0] = such_that(lt(field(0, "u"), constant(-900.0)), "x");  // a few rows
    const CompiledTransformation compiled(t, c);
    INFO("all rows: " << all_rows);
    REQUIRE_THROWS_WITH(apply(c, compiled), Catch::Matchers::Contains("lacks a field"));
    REQUIRE(c.field(2, "s").count_present() == 0);  // nothing written
  }
}
