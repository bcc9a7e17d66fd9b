// Rule errors are reported when a transformation is compiled, naming the
// transformation, the rule and the element.
#include <catch2/catch.hpp>

#include "topocoll/complex/builders.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
using Catch::Matchers::Contains;

namespace {

Transformation one(int n, int p, std::vector<Element> pattern, std::vector<Replacement> replacement) {
  Transformation t;
  t.name = "t";
  t.n = n;
  t.p = p;
  Rule r;
  r.name = "r";
  r.pattern = std::move(pattern);
  r.replacement = std::move(replacement);
  t.rules = {r};
  return t;
}

Complex with_u() {
  Complex c = line(5);
  c.fields(0).add("u", FieldType::float64());
  c.fields(0).add("tag", FieldType::symbol());
  return c;
}

}  // namespace

TEST_CASE("a right-hand side whose length differs from the pattern's") {
  Complex c = with_u();
  const auto t = one(0, 1, {any("x"), any("y")}, {Replacement::keep_value()});
  REQUIRE_THROWS_WITH(CompiledTransformation(t, c), Contains("transformation 't', rule 'r'") &&
                                                        Contains("1 values for a pattern of 2 elements"));
}

TEST_CASE("an unknown field, parameter or record type") {
  Complex c = with_u();
  REQUIRE_THROWS_AS(
      CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"u", field(0, "w")}})}), c),
      KeyError);
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"u", field(0, "w")}})}), c),
      Contains("rule 'r', replacement of element 0, field u") && Contains("'w'") &&
          Contains("fields: px, u, tag"));
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"u", parameter("dt")}})}), c),
      Contains("unknown parameter 'dt'") && Contains("parameters: none"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {typed("Vertex")}, {Replacement::keep_value()}), c),
                      Contains("element 0: unknown record type 'Vertex'"));
  // A test that reads another element, and an element that does not exist.
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {such_that(gt(field(1, "u"), constant(0.0))), any()},
                                                 {Replacement::keep_value(), Replacement::keep_value()}),
                                             c),
                      Contains("element 0") && Contains("reads element 1"));
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"u", field(3, "u")}})}), c),
      Contains("element 3 does not exist"));
  // No field was added by the failed compilations.
  REQUIRE(c.fields(0).names() == std::vector<std::string>{"px", "u", "tag"});
}

TEST_CASE("type mismatches") {
  Complex c = with_u();
  auto fails = [&](Expr e, const char* what) {
    INFO(to_string(e));
    REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"u", e}})}), c),
                        Contains(what));
  };
  fails(field(0, "u") + field(0, "tag"), "arithmetic on a float64 and a symbol");
  fails(select(field(0, "u"), constant(1.0), constant(2.0)), "condition of an if is a float64");
  fails(negation(field(0, "u")), "needs a bool");
  fails(symbol("a"), "field 'u' is a float64, and the value a symbol");
  fails(lt(field(0, "tag"), symbol("a")), "ordering a symbol and a symbol");
  // A test that is not a bool.
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {such_that(field(0, "u"))}, {Replacement::keep_value()}), c),
      Contains("element 0: the test is a float64, not a bool"));
  // A symbol test on a value field that holds numbers.
  Transformation t = one(0, 1, {sym("a")}, {Replacement::keep_value()});
  t.value_field = "u";
  REQUIRE_THROWS_WITH(CompiledTransformation(t, c),
                      Contains("tests the value field 'u', which is a float64"));
}

TEST_CASE("a fold over a dimension that does not exist, and invalid neighbourhoods") {
  Complex c = with_u();  // a 1-complex
  const Expr over_cofaces_of_edges =
      fold_result(fold(FoldOver::cofaces, 0, {"s"}, {constant(0.0)}, {accumulator("s") + 1.0}), "s");
  Complex e = line(4);
  e.fields(1).add("w", FieldType::float64());
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(1, 0, {any()}, {Replacement::fuse_with({{"w", over_cofaces_of_edges}})}), e),
      Contains("cofacesfold over 1-cells visits 2-cells, and a 1-complex has none"));
  const Expr over_faces_of_vertices =
      fold_result(fold(FoldOver::faces, 0, {"s"}, {constant(0.0)}, {accumulator("s") + 1.0}), "s");
  REQUIRE_THROWS_WITH(CompiledTransformation(
                          one(0, 1, {any()}, {Replacement::fuse_with({{"u", over_faces_of_vertices}})}), c),
                      Contains("facesfold over 0-cells visits -1-cells"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 0, {any()}, {Replacement::keep_value()}), c),
                      Contains("the neighbourhood p = 0 is invalid for n = 0"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 2, {any()}, {Replacement::keep_value()}), c),
                      Contains("p = 2 is invalid"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(2, 1, {any()}, {Replacement::keep_value()}), c),
                      Contains("n = 2 is not a dimension of this 1-complex"));
}

TEST_CASE("other malformed rules") {
  Complex c = with_u();
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {}, {}), c), Contains("empty pattern"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {repeated(any(), 1)}, {Replacement::keep_value()}), c),
                      Contains("every element is repeated"));
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {repeated(any(), 3, 2)}, {Replacement::keep_value()}), c),
      Contains("repetition 3..2 is invalid"));
  REQUIRE_THROWS_WITH(CompiledTransformation(one(0, 1, {any()}, {Replacement::copy_of(4)}), c),
                      Contains("copies element 4, which does not exist"));
  REQUIRE_THROWS_WITH(
      CompiledTransformation(one(0, 1, {any()}, {Replacement::fuse_with({{"2x", constant(1.0)}})}), c),
      Contains("2x"));
  Transformation t = one(0, 1, {any()}, {Replacement::keep_value()});
  t.rules[0].rate = -1;
  REQUIRE_THROWS_WITH(CompiledTransformation(t, c), Contains("rate -1 must be finite and >= 0"));
  t.rules.clear();
  REQUIRE_THROWS_WITH(CompiledTransformation(t, c), Contains("has no rule"));
  // A field created as two types by two rules.
  Transformation two = one(0, 1, {any()}, {Replacement::fuse_with({{"w", constant(1.0)}})});
  two.rules.push_back(two.rules[0]);
  two.rules[1].replacement = {Replacement::fuse_with({{"w", constant(true)}})};
  REQUIRE_THROWS_WITH(CompiledTransformation(two, c),
                      Contains("field 'w' is created as a float64 and here as a bool"));
}

TEST_CASE("explain() prints the plan: the anchor and why, the extension, the tests") {
  Complex c = sheet(3, 1);
  c.fields(3).add("value", FieldType::symbol());
  const CompiledTransformation token(models::token(), c);
  const std::string plan = token.explain();
  INFO(plan);
  REQUIRE_THAT(plan, Contains("transformation 'token' on 3-cells, 2-neighbours"));
  REQUIRE_THAT(plan, Contains("forward: <3,2>-path of 3 elements"));
  REQUIRE_THAT(
      plan, Contains("symbol index of value (candidates: element 0 'back element 1 'token element 2 'cell)"));
  REQUIRE_THAT(plan, Contains("extend right from the anchor, then left"));
  Complex g = grid(3, 3);
  g.fields(2).add("alive", FieldType::boolean());
  const std::string life = CompiledTransformation(models::game_of_life(), g).explain();
  INFO(life);
  REQUIRE_THAT(life, Contains("scanning every 2-cell (a wildcard: every cell is a candidate)"));
  REQUIRE_THAT(life, Contains("neighborsfold"));
}

TEST_CASE("created fields are declared by compiling, for the transformations compiled after") {
  Complex c = sheet(1, 1);
  models::declare_mechanics_records(c.values(), 3);
  const CompiledTransformation init0(models::init_vertices(3), c), init1(models::init_edges(3), c);
  const CompiledTransformation spring(models::update_spring(3), c);
  REQUIRE(spring.created_fields() ==
          std::vector<std::pair<std::string, FieldType>>{
              {"fx", FieldType::float64()}, {"fy", FieldType::float64()}, {"fz", FieldType::float64()}});
  REQUIRE(c.fields(1).get("fx").count_present() == 0);
  REQUIRE_NOTHROW(CompiledTransformation(models::integration(3), c));
}
