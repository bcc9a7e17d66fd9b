// The MGS front end: lexing, parsing, lowering to the IR, and the errors.
#include <catch2/catch.hpp>

#include "lang/lexer.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/models/transformations.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::lang;
using rewrite::CompiledTransformation;

namespace {

const char* token_text = R"(
(* the seed's token, with named rules (* comments nest *) *)
trans <3,2> token = {
  forward = 'back, 'token, 'cell => 'cell, 'back, 'token ;
  turn = `back, `token => `token, `back   // both quotes spell a symbol
} ;;
)";

/// The error compile() throws on `text`, or fails the test.
SyntaxError error_of(const std::string& text) {
  try {
    (void)compile(text, "bad.mgs");
  } catch (const SyntaxError& e) {
    return e;
  }
  FAIL("no error for: " << text);
  throw;
}

Complex token_sheet(int n) {
  Complex c = sheet(n, 1);
  c.fields(3).add("value", FieldType::symbol());
  for (CellId v = 0; v < n; ++v) c.values().set(3, v, "value", c.values().symbols().intern("cell"));
  c.values().set(3, 0, "value", c.values().symbols().intern("back"));
  c.values().set(3, 1, "value", c.values().symbols().intern("token"));
  return c;
}

}  // namespace

TEST_CASE("the lexer: comments, both quotes, the seed's closing quote, <undef>, ';;' and '; ;'") {
  const Source s("x.mgs", "(* a (* nested *) comment *) 'e1' `v ( 'v2) <undef> ;; // end\n1.5e-3 42");
  const auto tokens = tokenize(s);
  std::vector<std::string> texts;
  for (const auto& t : tokens) texts.push_back(t.text);
  REQUIRE(tokens[0].kind == Tok::symbol);
  REQUIRE(tokens[0].text == "e1");
  REQUIRE(tokens[1].text == "v");
  REQUIRE(tokens[3].kind == Tok::symbol);
  REQUIRE(tokens[3].text == "v2");
  REQUIRE(tokens[4].is(")"));
  REQUIRE(tokens[5].kind == Tok::undef);
  REQUIRE(tokens[6].is(";;"));
  REQUIRE(tokens[7].kind == Tok::real);
  REQUIRE(tokens[8].kind == Tok::integer);
  REQUIRE(tokens.back().kind == Tok::end);
}

TEST_CASE("errors name the file, line and column, and show the line with a caret") {
  const SyntaxError e = error_of("trans <0> t = {\n  x => x + { u = y }\n};;");
  REQUIRE(e.file() == "bad.mgs");
  REQUIRE(e.line() == 2);
  REQUIRE(e.column() == 18);
  const std::string what = e.what();
  REQUIRE(what.find("bad.mgs:2:18: error: transformation 't', rule 1: unknown name 'y'") == 0);
  REQUIRE(what.find(" 2 |   x => x + { u = y }\n   | " + std::string(17, ' ') + "^\n") == std::string::npos);
  REQUIRE(what.find(" 2 |   x => x + { u = y }\n   | " + std::string(17, ' ') + "^") != std::string::npos);
}

TEST_CASE("unknown names suggest the nearest one") {
  REQUIRE(std::string(
              error_of("fun dist(a, b) = a - b;;\ntrans <0> t = { x => x + { u = dsit(x, x) } };;").what())
              .find("unknown name 'dsit' (did you mean 'dist'?)") != std::string::npos);
  REQUIRE(error_of("record Edge = { k:float, L0:float };;\ntrans <1> t = { e:Edge => e + { k = e.kk } };;")
              .message()
              .find("unknown field 'kk' of Edge (did you mean 'k'?)") != std::string::npos);
  REQUIRE(error_of("record Edge = { k:float };;\ntrans <1> t = { e:Egde => e };;")
              .message()
              .find("unknown record type 'Egde' (did you mean 'Edge'?)") != std::string::npos);
}

TEST_CASE("malformed programs: each a clear error at its place") {
  struct Case {
    const char* text;
    const char* message;
    int line, column;
  };
  const Case cases[] = {
      {"(* never closed", "unterminated comment", 1, 1},
      {"x := \"abc;;", "unterminated string", 1, 6},
      {"trans <0> t = { x => x ;;", "expected '}' to close the '{' opened at line 1, column 15", 1, 24},
      {"trans <0> t = { x => ... };;", "'...' left in a listing", 1, 22},
      {"trans <0> t = { x, x => x, x };;", "'x' is used twice in this path", 1, 20},
      {"trans <0,1> t = { x, y => y };;", "the replacement has 1 value for a pattern of 2 elements", 1, 27},
      {"trans <0> t = { x => x }", "expected ';;' to end the phrase", 1, 25},
      {"c := 1 / 0;;", "division by zero in a constant expression", 1, 10},
      {"trans <0> t [dt = 1.0 / (2 - 2)] = { x => x };;", "division by zero", 1, 26},
      {"fun f(n) = f(n);;\ntrans <0> t = { x => x + { u = f(1) } };;", "recurses more than 64 levels", 1, 12},
      {"trans <0> t = { x => if x.u > 0 then 1 fi };;", "expected 'else' (an 'if' needs its 'else')", 1, 40},
      {"trans <0> t = { x => x + { u = x.v } ;; }", "expected '}'", 1, 38},
      {"fun x(a) = a;;\nx := 2;;", "'x' is already declared at line 1, column 5", 2, 1},
      {"trans <2,2> t = { x => x };;", "p differs from n", 1, 1},
      {"trans <0> t = { x => x + { u = \"s\" } };;", "strings have no field type", 1, 32},
      {"record R = { a:flaot };;", "unknown field type 'flaot' (did you mean 'float'?)", 1, 14},
      {"trans <0> t = { x => self.(3) };;", "", 0, 0},  // a number is read as a cell reference: allowed
      {"$", "unexpected character '$'", 1, 1},
      {"trans <0> t = { x |north> y => x, y };;", "needs a GBF (gbf G = <...>;;)", 1, 27},
      {"patch p = { a:[dim=0] b:[dim=0] => };;\npatch q = { => };;", "", 0, 0},
  };
  for (const auto& c : cases) {
    INFO(c.text);
    if (c.line == 0) {
      try {
        (void)compile(c.text, "bad.mgs");
      } catch (const SyntaxError& e) {
        INFO(e.what());
      }
      continue;
    }
    const SyntaxError e = error_of(c.text);
    INFO(e.what());
    REQUIRE(e.message().find(c.message) != std::string::npos);
    REQUIRE(e.line() == c.line);
    REQUIRE(e.column() == c.column);
  }
}

TEST_CASE("the token written as text compiles to the same plan as the catalogue's and moves the same") {
  const Program program = compile(token_text, "token.mgs");
  REQUIRE(program.transformations().size() == 1);
  const rewrite::Transformation& text = *program.transformation("token");
  REQUIRE(text.n == 3);
  REQUIRE(text.p == 2);
  Complex a = token_sheet(12), b = token_sheet(12);
  const CompiledTransformation from_text(text, a), built(models::token(3, 2), b);
  REQUIRE(from_text.explain() == built.explain());
  for (int step = 0; step < 30; ++step) {
    apply(a, from_text);
    apply(b, built);
    for (CellId v = 0; v < 12; ++v) REQUIRE(a.values().get(3, v, "value") == b.values().get(3, v, "value"));
  }
}

TEST_CASE("Life and diffusion as text: the catalogue's plans, folds named after the lambda's accumulator") {
  const Program program = compile(R"(
    trans <2,0> life = {
      life = c => let n = neighborsfold(fun x n -> n + (if x.alive then 1 else 0 fi), 0, c) in
           c + { alive = n == 3 || (c.alive && n == 2) }
    };;
    trans <2,1> diffusion [rate = 0.1] = {
      diffuse = x => x + { u = x.u + rate * neighborsfold(\y, s. s + (y.u - x.u), 0.0, x) }
    };;
  )");
  Complex grid = ring(10);
  grid.fields(2).add("alive", FieldType::boolean());
  grid.fields(2).add("u", FieldType::float64());
  REQUIRE(CompiledTransformation(*program.transformation("life"), grid).explain() ==
          CompiledTransformation(models::game_of_life("alive"), grid).explain());
  REQUIRE(CompiledTransformation(*program.transformation("diffusion"), grid).explain() ==
          CompiledTransformation(models::diffusion(2, 1, "u"), grid).explain());
}

TEST_CASE("the seed's spring and integration rules, with user functions inlined") {
  const Program program = compile(R"(
    record Vertex = { px:float, py:float, pz:float, vx:float, vy:float, vz:float,
                      ax:float, ay:float, az:float, m:float } ; ;
    record Edge = { k:float, L0:float, mu:float, vL:float, vi:cell, vj:cell } ; ;
    fun d(a, b) = (b.px - a.px, b.py - a.py);;
    fun dist(a, b) = sqrt((b.px - a.px) * (b.px - a.px) + (b.py - a.py) * (b.py - a.py) + (b.pz - a.pz) * (b.pz - a.pz));;
    trans <0> integration [delta_t = 0.01] = {
      vi:Vertex =>
        let forces = cofacesfold(
          (fun e acc -> let ve = self.(e) in
             if (vi == ve.vi) then { fx = acc.fx - ve.fx, fy = acc.fy - ve.fy, fz = acc.fz - ve.fz }
             else { fx = acc.fx + ve.fx, fy = acc.fy + ve.fy, fz = acc.fz + ve.fz } fi),
          { fx = 0.0, fy = 0.0, fz = 0.0 }, vi) in
        vi + { ax = forces.fx / vi.m, ay = forces.fy / vi.m, az = forces.fz / vi.m,
               vx = vi.vx + delta_t * vi.ax, vy = vi.vy + delta_t * vi.ay, vz = vi.vz + delta_t * vi.az,
               px = vi.px + delta_t * vi.vx, py = vi.py + delta_t * vi.vy, pz = vi.pz + delta_t * vi.vz }
    };;
  )");
  REQUIRE(program.record_types().size() == 2);
  REQUIRE(program.record_types()[1].fields[4].second == FieldType::cell(0));
  const rewrite::Transformation& t = *program.transformation("integration");
  REQUIRE(t.parameters.at("delta_t") == Value{0.01});
  REQUIRE(t.rules.size() == 1);
  REQUIRE(t.rules[0].pattern[0].record_type == "Vertex");
  REQUIRE(t.rules[0].replacement[0].kind == rewrite::Replacement::Kind::fuse);
  REQUIRE(t.rules[0].replacement[0].assignments.size() == 9);
  // The IR is the catalogue's: one cofaces fold selecting on the edge's first end.
  const rewrite::Transformation built = models::integration(3);
  std::vector<std::string> names{"vi"};
  for (std::size_t i = 0; i < 9; ++i) {
    const auto& [field, expr] = t.rules[0].replacement[0].assignments[i];
    bool found = false;
    for (const auto& [f, e] : built.rules[0].replacement[0].assignments)
      if (f == field) {
        found = true;
        INFO(field);
        REQUIRE(rewrite::to_string(expr, names) == rewrite::to_string(e, names));
      }
    REQUIRE(found);
  }
}

TEST_CASE("the seed's surgery lowers to a merge of two boundary faces, with the vertex values") {
  const Program program = compile(R"(
    fun average_0(a, b) = { px = (a.px + b.px) / 2.0 };;
    patch surgery = {
      f1:[dim=2, (e11,e12,e13,e14) in faces]
      v11 < e11 > v12 < e12 > v13 < e13 > v14 < e14 > v11
      f2:[dim=2, (e21,e22,e23,e24) in faces]
      v21 < e21 > v22 < e22 > v23 < e23 > v24 < e24 > v21
      [v11.px - v21.px < 0.05]
      =>
      'v1:[dim=0, faces=(), cofaces=('e1','e4')@unmatched_cofaces(v11,v21), average_0(v11,v21)]
      'f:[dim=2, faces=('e1','e2','e3','e4'), cofaces=cofaces(f1,f2)]
    };;
  )");
  const rewrite::Patch& p = *program.patch("surgery");
  REQUIRE(p.clauses.size() == 18);
  // The chains give each polygon's vertices, in the order of its edges.
  REQUIRE(p.incidences.empty());
  REQUIRE(p.clauses[0].vertices == std::vector<std::string>{"v11", "v12", "v13", "v14"});
  REQUIRE(p.clauses[0].name == "f1");
  REQUIRE(p.clauses[0].on_boundary);
  REQUIRE(p.clauses[0].faces == std::vector<std::string>{"e11", "e12", "e13", "e14"});
  REQUIRE(p.rhs.size() == 1);
  REQUIRE(p.rhs[0].kind == rewrite::PatchOp::Kind::merge);
  REQUIRE(p.rhs[0].cells == std::vector<std::string>{"f1", "f2"});
  REQUIRE(p.rhs[0].values.size() == 1);
  REQUIRE(p.rhs[0].values[0].first == "v11");
  for (const auto& c : p.clauses)
    if (c.name[0] == 'e') REQUIRE(c.dim == 1);
  REQUIRE(p.predicate);
}

TEST_CASE("a deeply nested expression is an error, not a stack overflow") {
  const std::string deep = "x := " + std::string(5000, '(') + "1" + std::string(5000, ')') + ";;";
  REQUIRE(error_of(deep).message().find("nests too deeply") != std::string::npos);
}

TEST_CASE("a rule's rate, also on a one-variable pattern (x ={ rate = r }=> ...)") {
  const Program p = compile("trans <0> t = { x ={ rate = 2.5 }=> x ; y, z ={ rate = 4 }=> z, y };;");
  const rewrite::Transformation& t = *p.transformation("t");
  REQUIRE(t.rules.size() == 2);
  REQUIRE(t.rules[0].rate == 2.5);
  REQUIRE(t.rules[0].name.empty());
  REQUIRE(t.rules[1].rate == 4.0);
}

TEST_CASE("a state type in a pattern tests its fields and its fixed values") {
  const Program p = compile(R"(
    record Cell = { size:float };;
    state Germ0 = Cell + { grow = 0 };;
    trans <0> sprout = { x:Germ0 => x + { grow = 1 } };;
  )");
  REQUIRE(p.states().size() == 1);
  REQUIRE(p.record_types()[1].fields.size() == 2);
  Complex c = line(4);
  c.fields(0).add("size", FieldType::float64());
  c.fields(0).add("grow", FieldType::int64());
  for (CellId v = 0; v < 4; ++v) {
    c.values().set(0, v, "size", 1.0);
    c.values().set(0, v, "grow", std::int64_t{v % 2});
  }
  for (const RecordType& t : p.record_types()) c.values().record_types().declare(t);
  const CompiledTransformation sprout(*p.transformation("sprout"), c);
  const ApplyResult r = apply(c, sprout);
  REQUIRE(r.applied[0] == 2);  // the two cells with grow = 0
  for (CellId v = 0; v < 4; ++v) REQUIRE(c.values().get(0, v, "grow") == Value{std::int64_t{1}});
}

TEST_CASE("a record name called on an element is its type test, Edge(x) the same as x:Edge") {
  const Program p = compile(R"(
    record Spring = { k:float, l0:float };;
    trans <1> stiffen = { e / Spring(e) && e.k < 2.0 => e + { k = e.k * 2.0 } };;
    trans <1> typed = { e:Spring / e.k < 2.0 => e + { k = e.k * 2.0 } };;
    patch cut = { e:[dim=1, Spring(e)] => };;
    patch cut_guard = { e:[dim=1] [Spring(e)] => };;
  )");
  const auto& a = *p.transformation("stiffen");
  const auto& b = *p.transformation("typed");
  CHECK(a.rules[0].pattern[0].record_type == "Spring");
  CHECK(rewrite::to_string(a.rules[0].pattern[0].test) == rewrite::to_string(b.rules[0].pattern[0].test));
  CHECK(p.patch("cut")->clauses[0].record_type == "Spring");
  CHECK(!p.patch("cut")->clauses[0].test);
  CHECK(p.patch("cut_guard")->clauses[0].record_type == "Spring");
  CHECK(!p.patch("cut_guard")->predicate);

  // Only springs with both fields present are stiffened.
  Complex c = line(4);
  c.fields(1).add("k", FieldType::float64());
  c.fields(1).add("l0", FieldType::float64());
  for (CellId e = 0; e < 3; ++e) {
    c.values().set(1, e, "k", 1.0);
    if (e != 1) c.values().set(1, e, "l0", 1.0);
  }
  c.fields(1).get("l0").set_present(1, false);
  for (const RecordType& t : p.record_types()) c.values().record_types().declare(t);
  const ApplyResult r = apply(c, CompiledTransformation(a, c));
  CHECK(r.applied[0] == 2);
  CHECK(c.values().get(1, 1, "k") == Value{1.0});

  // Elsewhere than a guard's conjuncts it is an error that says where it works.
  CHECK_THAT(
      error_of("record Spring = {k};;\ntrans <1> t = { e => if Spring(e) then 1.0 else 0.0 fi };;").message(),
      Catch::Contains("supported as a guard"));
  CHECK_THAT(error_of("record Spring = {k};;\ntrans <1> t = { e / Spring(f) => e };;").message(),
             Catch::Contains("'f', which is not an element of this path"));
  CHECK_THAT(error_of("record A = {k};;\nrecord B = {l};;\ntrans <1> t = { e:A / B(e) => e };;").message(),
             Catch::Contains("'e' is typed A and tested as B"));
}

TEST_CASE("<undef> is an empty value: matched by a pattern, written by a replacement, tested in guards") {
  const Program p = compile(R"(
    record Vertex = { vi:cell, u };;
    trans <0,1> move = { x / x == `p, <undef> => <undef>, x };;
    trans <0,1> clear = { x / x.u > 1.0 => x + { u = <undef> } };;
    trans <0,1> refill = { x / x.u == <undef> => x + { u = 0.0 } };;
    trans <0,1> unlinked = { x:Vertex / x.vi == <undef> => x + { u = 5.0 } };;
  )");
  const auto& move = *p.transformation("move");
  CHECK(rewrite::to_string(move.rules[0].pattern[1].test) == "!(present($1.value))");
  CHECK(move.rules[0].replacement[0].absent == std::vector<std::string>{"value"});
  CHECK(p.transformation("clear")->rules[0].replacement[0].absent == std::vector<std::string>{"u"});
  CHECK(rewrite::to_string(p.transformation("refill")->rules[0].pattern[0].test) == "!(present($0.u))");
  // A cell field's <undef> is the empty reference, as before.
  CHECK_THAT(rewrite::to_string(p.transformation("unlinked")->rules[0].pattern[0].test),
             Catch::Contains("none"));

  // The token `p walks into the empty positions of a line, one neighbour a step;
  // every other position stays empty.
  Complex c = line(5);
  c.fields(0).add("value", FieldType::symbol());
  c.values().set(0, 0, "value", c.values().symbols().intern("p"));
  for (CellId v = 1; v < 5; ++v) c.values().set(0, v, "value", c.values().symbols().intern("wall"));
  for (CellId v = 1; v < 5; ++v) c.fields(0).get("value").write_symbol(static_cast<std::size_t>(v), 0, false);
  const CompiledTransformation step(move, c);
  CellId at = 0;
  for (int s = 1; s <= 6; ++s) {
    REQUIRE(apply(c, step).applied[0] == 1);
    std::vector<CellId> held;
    for (CellId v = 0; v < 5; ++v)
      if (c.fields(0).get("value").present(static_cast<std::size_t>(v))) held.push_back(v);
    REQUIRE(held.size() == 1);
    REQUIRE(std::abs(held[0] - at) == 1);
    REQUIRE(c.values().get(0, held[0], "value") == Value{c.values().symbols().intern("p")});
    at = held[0];
  }

  // Fields go absent and come back.
  Complex d = line(3);
  d.fields(0).add("u", FieldType::float64());
  for (CellId v = 0; v < 3; ++v) d.values().set(0, v, "u", static_cast<double>(v));
  apply(d, CompiledTransformation(*p.transformation("clear"), d));
  CHECK(d.fields(0).get("u").present(0));
  CHECK(!d.fields(0).get("u").present(2));
  CHECK(apply(d, CompiledTransformation(*p.transformation("refill"), d)).applied[0] == 1);
  CHECK(d.values().get(0, 2, "u") == Value{0.0});
}
