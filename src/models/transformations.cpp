#include "topocoll/models/transformations.hpp"

#include "models/building_blocks.hpp"
#include "topocoll/values/values.hpp"

namespace topocoll::models {

using namespace rewrite;
using namespace detail;

Transformation token(int n, int p) {
  Transformation t;
  t.name = "token";
  t.n = n;
  t.p = p;
  t.rules.push_back(one_rule("forward", {sym("back"), sym("token"), sym("cell")},
                             {Replacement::value(symbol("cell")), Replacement::value(symbol("back")),
                              Replacement::value(symbol("token"))}));
  t.rules.push_back(one_rule("turn", {sym("back"), sym("token")},
                             {Replacement::value(symbol("token")), Replacement::value(symbol("back"))}));
  return t;
}

void declare_mechanics_records(Values& values, int embedding) {
  check_embedding(embedding, "declare_mechanics_records");
  RecordType vertex{"Vertex", {}};
  for (const char* prefix : {"p", "v", "a"})
    for (int a = 0; a < embedding; ++a) vertex.fields.emplace_back(coord(prefix, a), FieldType::float64());
  vertex.fields.emplace_back("m", FieldType::float64());
  values.record_types().declare(vertex);
  values.record_types().declare(RecordType{"Edge",
                                           {{"k", FieldType::float64()},
                                            {"L0", FieldType::float64()},
                                            {"mu", FieldType::float64()},
                                            {"vL", FieldType::float64()},
                                            {"vi", FieldType::cell(0)},
                                            {"vj", FieldType::cell(0)}}});
}

Transformation init_vertices(int embedding) {
  check_embedding(embedding, "init_vertices");
  Transformation t;
  t.name = "init_0";
  t.n = 0;
  t.p = 1;
  std::vector<std::pair<std::string, Expr>> fields{{"m", constant(1.0)}};
  for (const char* prefix : {"v", "a"})
    for (int a = 0; a < embedding; ++a) fields.emplace_back(coord(prefix, a), constant(0.0));
  t.rules.push_back(one_rule("init", {any("v")}, {Replacement::fuse_with(fields)}));
  return t;
}

Transformation init_edges(int embedding) {
  check_embedding(embedding, "init_edges");
  Transformation t;
  t.name = "init_1";
  t.n = 1;
  t.p = 0;
  t.parameters = {{"k", 10.0}, {"mu", 2.0}};
  // The faces of an edge come in increasing id order: the first is vi.
  const Expr none = constant(CellRef{0, -1});
  const Expr first = eq(accumulator("vi"), none);
  const Expr ends =
      fold(FoldOver::faces, 0, {"vi", "vj"}, {none, none},
           {select(first, item_cell(), accumulator("vi")), select(first, accumulator("vj"), item_cell())});
  const Expr vi = fold_result(ends, "vi"), vj = fold_result(ends, "vj");
  Expr length2;
  for (int a = 0; a < embedding; ++a) {
    const Expr d = cell_field(vj, coord("p", a)) - cell_field(vi, coord("p", a));
    length2 = a == 0 ? d * d : length2 + d * d;
  }
  t.rules.push_back(one_rule("init", {any("e")},
                             {Replacement::fuse_with({{"vi", vi},
                                                      {"vj", vj},
                                                      {"k", parameter("k")},
                                                      {"mu", parameter("mu")},
                                                      {"L0", unary(Op::sqrt, length2)},
                                                      {"vL", constant(0.0)}})}));
  return t;
}

Transformation update_spring(int embedding) {
  check_embedding(embedding, "update_spring");
  Transformation t;
  t.name = "update_spring";
  t.n = 1;
  t.p = 0;
  const Expr vi = field(0, "vi"), vj = field(0, "vj");
  std::vector<Expr> d(static_cast<std::size_t>(embedding));
  Expr length2, approach;
  for (int a = 0; a < embedding; ++a) {
    const auto u = static_cast<std::size_t>(a);
    d[u] = cell_field(vj, coord("p", a)) - cell_field(vi, coord("p", a));
    const Expr closing = (cell_field(vj, coord("v", a)) - cell_field(vi, coord("v", a))) * d[u];
    length2 = a == 0 ? d[u] * d[u] : length2 + d[u] * d[u];
    approach = a == 0 ? closing : approach + closing;
  }
  const Expr L = unary(Op::sqrt, length2);
  const Expr vL = approach / L;
  const Expr f = field(0, "k") * (field(0, "L0") - L) - field(0, "mu") * vL;
  std::vector<std::pair<std::string, Expr>> out{{"vL", vL}};
  for (int a = 0; a < embedding; ++a)
    out.emplace_back(coord("f", a), f * (d[static_cast<std::size_t>(a)] / L));
  t.rules.push_back(one_rule("spring", {typed("Edge", "e")}, {Replacement::fuse_with(out)}));
  return t;
}

Transformation integration(int embedding) {
  check_embedding(embedding, "integration");
  Transformation t;
  t.name = "integration";
  t.n = 0;
  t.p = 1;
  t.parameters = {{"delta_t", 0.01}};
  std::vector<std::string> names;
  std::vector<Expr> init, step;
  const Expr own_end = eq(cell(0), item_field("vi"));
  for (int a = 0; a < embedding; ++a) {
    const std::string fa = coord("f", a);
    names.push_back(fa);
    init.push_back(constant(0.0));
    step.push_back(select(own_end, accumulator(fa) - item_field(fa), accumulator(fa) + item_field(fa)));
  }
  const Expr forces = fold(FoldOver::cofaces, 0, names, init, step);
  const Expr dt = parameter("delta_t");
  std::vector<std::pair<std::string, Expr>> out;
  for (int a = 0; a < embedding; ++a) {
    out.emplace_back(coord("a", a), fold_result(forces, coord("f", a)) / field(0, "m"));
    out.emplace_back(coord("v", a), field(0, coord("v", a)) + dt * field(0, coord("a", a)));
    out.emplace_back(coord("p", a), field(0, coord("p", a)) + dt * field(0, coord("v", a)));
  }
  t.rules.push_back(one_rule("euler", {typed("Vertex", "vi")}, {Replacement::fuse_with(out)}));
  return t;
}

Transformation game_of_life(const std::string& name) {
  Transformation t;
  t.name = "life";
  t.n = 2;
  t.p = 0;
  const Expr alive = field(0, name);
  const Expr count = fold_result(fold(FoldOver::neighbors, 0, {"n"}, {constant(std::int64_t{0})},
                                      {accumulator("n") + select(item_field(name), constant(std::int64_t{1}),
                                                                 constant(std::int64_t{0}))}),
                                 "n");
  const Expr three = eq(count, constant(std::int64_t{3}));
  const Expr next = any_of(three, all_of(alive, eq(count, constant(std::int64_t{2}))));
  t.rules.push_back(one_rule("life", {any("c")}, {Replacement::fuse_with({{name, next}})}));
  return t;
}

Transformation diffusion(int n, int p, const std::string& name) {
  Transformation t;
  t.name = "diffusion";
  t.n = n;
  t.p = p;
  t.parameters = {{"rate", 0.1}};
  const Expr u = field(0, name);
  const Expr flow = fold_result(
      fold(FoldOver::neighbors, 0, {"s"}, {constant(0.0)}, {accumulator("s") + (item_field(name) - u)}), "s");
  t.rules.push_back(
      one_rule("diffuse", {any("x")}, {Replacement::fuse_with({{name, u + parameter("rate") * flow}})}));
  return t;
}

}  // namespace topocoll::models
