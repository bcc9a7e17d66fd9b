#include "topocoll/pattern/models.hpp"

#include <cmath>
#include <functional>

#include "core/check.hpp"
#include "topocoll/values/values.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/pattern/compiled.hpp"
#include "topocoll/pattern/compiled_patch.hpp"
#include "topocoll/schedule/scheduler.hpp"

namespace topocoll::pattern::models {

namespace {

const char* const axes[3] = {"x", "y", "z"};

void check_embedding(int embedding, const char* where) {
  TC_REQUIRE(embedding == 2 || embedding == 3, ValueError,
             where << ": embedding = " << embedding << " (2 or 3 coordinates)");
}

std::string coord(const char* prefix, int axis) { return std::string(prefix) + axes[axis]; }

Rule one_rule(std::string name, std::vector<Element> pattern, std::vector<Replacement> replacement) {
  Rule r;
  r.name = std::move(name);
  r.pattern = std::move(pattern);
  r.replacement = std::move(replacement);
  return r;
}

}  // namespace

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
  const Expr ends = fold(FoldOver::faces, 0, {"vi", "vj"}, {none, none},
                         {select(first, item_cell(), accumulator("vi")),
                          select(first, accumulator("vj"), item_cell())});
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
  for (int a = 0; a < embedding; ++a) out.emplace_back(coord("f", a), f * (d[static_cast<std::size_t>(a)] / L));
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
  const Expr count = fold_result(
      fold(FoldOver::neighbors, 0, {"n"}, {constant(std::int64_t{0})},
           {accumulator("n") + select(item_field(name), constant(std::int64_t{1}), constant(std::int64_t{0}))}),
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
  const Expr flow = fold_result(fold(FoldOver::neighbors, 0, {"s"}, {constant(0.0)},
                                     {accumulator("s") + (item_field(name) - u)}),
                                "s");
  t.rules.push_back(one_rule("diffuse", {any("x")}, {Replacement::fuse_with({{name, u + parameter("rate") * flow}})}));
  return t;
}

Patch surgery(int dimension, double epsilon, int corners) {
  TC_REQUIRE(dimension == 2 || dimension == 3, ValueError, "surgery: dimension = " << dimension << " (2 or 3)");
  TC_REQUIRE(std::isfinite(epsilon) && epsilon > 0, ValueError, "surgery: epsilon = " << epsilon << " must be > 0");
  const int k = corners > 0 ? corners : dimension == 3 ? 4 : 2;
  Patch p;
  p.name = "surgery";
  Clause f1, f2;
  f1.name = "f1";
  f2.name = "f2";
  f1.dim = f2.dim = dimension - 1;
  f1.on_boundary = f2.on_boundary = true;
  Expr close;
  for (int i = 0; i < k; ++i) {
    Clause a, b;
    a.name = "a" + std::to_string(i + 1);
    b.name = "b" + std::to_string(i + 1);
    a.dim = b.dim = 0;
    // Kept (~a1): two pairs of faces that share vertices merge in the same step.
    a.keep = b.keep = true;
    (dimension == 3 ? f1.vertices : f1.faces).push_back(a.name);
    (dimension == 3 ? f2.vertices : f2.faces).push_back(b.name);
    p.clauses.push_back(a);
    p.clauses.push_back(b);
  }
  p.clauses.insert(p.clauses.begin(), {f1, f2});
  // Element indices: f1 = 0, f2 = 1, then a1, b1, a2, b2, ...
  const char* axes[3] = {"px", "py", "pz"};
  for (int i = 0; i < k; ++i) {
    const int ai = 2 + 2 * i, bi = 3 + 2 * i;
    Expr d2;
    for (int a = 0; a < (dimension == 3 ? 3 : 2); ++a) {
      const Expr d = field(ai, axes[a]) - field(bi, axes[a]);
      d2 = a == 0 ? d * d : d2 + d * d;
    }
    const Expr ok = lt(d2, constant(epsilon * epsilon));
    close = i == 0 ? ok : all_of(close, ok);
  }
  p.predicate = close;
  p.near.push_back({"f1", "f2", epsilon});
  // The corner pairs too: checked as soon as the lists bind them, these prune the
  // rotations of f2's list that do not pair its corners with f1's (the predicate, over
  // complete matches only, decides exactly).
  for (int i = 0; i < k; ++i) p.near.push_back({"a" + std::to_string(i + 1), "b" + std::to_string(i + 1), epsilon});
  p.rhs.push_back(merge("f1", "f2"));
  return p;
}

namespace {

std::vector<std::string> coords(int embedding) {
  std::vector<std::string> out{"px", "py"};
  if (embedding == 3) out.push_back("pz");
  return out;
}

Clause vertex_clause(const std::string& name, bool edge_point) {
  Clause c;
  c.name = name;
  c.dim = 0;
  c.keep = true;
  // Old vertices have edge_point = false (set every level), new ones true.
  c.test = edge_point ? field(0, "edge_point") : negation(field(0, "edge_point"));
  return c;
}

Clause cell_clause(const std::string& name, int dim, std::vector<std::string> vertices, bool keep) {
  Clause c;
  c.name = name;
  c.dim = dim;
  c.keep = keep;
  if (dim == 1) c.faces = std::move(vertices);
  else c.vertices = std::move(vertices);
  return c;
}

/// Element k's test reads element k: the clause tests are written for element 0
/// and moved to their index here.
Expr at_element(const Expr& e, int k) {
  if (!e) return e;
  auto n = std::make_shared<ExprNode>(*e);
  if (n->kind == ExprNode::Kind::field || n->kind == ExprNode::Kind::cell) n->element = k;
  for (auto& a : n->args) a = at_element(a, k);
  return n;
}

void fix_tests(Patch& p) {
  for (std::size_t k = 0; k < p.clauses.size(); ++k) p.clauses[k].test = at_element(p.clauses[k].test, static_cast<int>(k));
}

int element(const Patch& p, const std::string& name) {
  for (std::size_t k = 0; k < p.clauses.size(); ++k)
    if (p.clauses[k].name == name) return static_cast<int>(k);
  TC_FAIL(std::logic_error, "internal error: no clause " << name);
}

Transformation vertex_rule(std::string name, std::vector<std::pair<std::string, Expr>> values, std::string type = "") {
  Transformation t;
  t.name = std::move(name);
  t.n = 0;
  t.p = 1;
  Rule r;
  r.pattern = {type.empty() ? any("v") : typed(type, "v")};
  r.replacement = {Replacement::fuse_with(std::move(values))};
  t.rules = {r};
  return t;
}

/// Old vertices take their new positions q.
Transformation move_to_q(int embedding) {
  std::vector<std::pair<std::string, Expr>> values;
  for (const auto& c : coords(embedding)) values.emplace_back(c, field(0, "q" + c.substr(1)));
  return vertex_rule("subdivision_move", values, "SubdivisionOld");
}

RecordType old_vertex_type(int embedding) {
  RecordType t{"SubdivisionOld", {}};
  for (const auto& c : coords(embedding)) t.fields.emplace_back("q" + c.substr(1), FieldType::float64());
  return t;
}

Patch edge_points(const std::string& name, int embedding, bool with_faces,
                  const std::function<Expr(const Patch&, const std::string&)>& position) {
  Patch p;
  p.name = name;
  Clause e = cell_clause("e", 1, {"a", "b"}, false);
  p.clauses.push_back(e);
  if (with_faces) {
    p.clauses.push_back(cell_clause("f", 2, {}, true));
    p.clauses.push_back(cell_clause("g", 2, {}, true));
    p.incidences = {{"e", "f"}, {"e", "g"}};
  }
  p.clauses.push_back(vertex_clause("a", false));
  p.clauses.push_back(vertex_clause("b", false));
  fix_tests(p);
  std::vector<std::pair<std::string, Expr>> values;
  for (const auto& c : coords(embedding)) values.emplace_back(c, position(p, c));
  values.emplace_back("edge_point", constant(true));
  p.rhs.push_back(with_values(split_edge("e", "m"), values));
  return p;
}

}  // namespace

Subdivision loop_subdivision() {
  Subdivision s;
  s.name = "loop";
  s.records = {old_vertex_type(3)};
  // Old vertices: q = (1 - n beta) v + beta sum(neighbours).
  std::vector<std::string> acc{"n", "sx", "sy", "sz"};
  std::vector<Expr> init{constant(0.0), constant(0.0), constant(0.0), constant(0.0)};
  std::vector<Expr> step{accumulator("n") + 1.0, accumulator("sx") + item_field("px"), accumulator("sy") + item_field("py"),
                         accumulator("sz") + item_field("pz")};
  const Expr around = fold(FoldOver::neighbors, 0, acc, init, step);
  const Expr n = fold_result(around, "n");
  const Expr c = 0.375 + 0.25 * unary(Op::cos, (2.0 * 3.14159265358979323846) / n);
  const Expr beta = (0.625 - c * c) / n;
  std::vector<std::pair<std::string, Expr>> q;
  for (const char* a : {"x", "y", "z"})
    q.emplace_back(std::string("q") + a,
                   (1.0 - n * beta) * field(0, std::string("p") + a) + beta * fold_result(around, std::string("s") + a));
  q.emplace_back("edge_point", constant(false));
  s.before = {vertex_rule("loop_vertices", q)};
  // Edge points from the edge's ends a, b and the opposite vertices c, d (added
  // below, with the positions).
  s.edges = edge_points("loop_edges", 3, true, [](const Patch& p, const std::string& x) { return field(element(p, "a"), x); });
  s.edges.clauses[static_cast<std::size_t>(element(s.edges, "f"))].vertices = {"a", "b", "c"};
  s.edges.clauses[static_cast<std::size_t>(element(s.edges, "g"))].vertices = {"a", "b", "d"};
  s.edges.clauses.push_back(vertex_clause("c", false));
  s.edges.clauses.push_back(vertex_clause("d", false));
  fix_tests(s.edges);
  // Recompile the positions now that c and d exist (their indices are known).
  {
    std::vector<std::pair<std::string, Expr>> values;
    for (const auto& x : coords(3))
      values.emplace_back(x, 0.375 * (field(element(s.edges, "a"), x) + field(element(s.edges, "b"), x)) +
                                 0.125 * (field(element(s.edges, "c"), x) + field(element(s.edges, "d"), x)));
    values.emplace_back("edge_point", constant(true));
    s.edges.rhs = {with_values(split_edge("e", "m"), values)};
  }
  // Every triangle (now a hexagon a x b y c z) into four.
  Patch& f = s.faces;
  f.name = "loop_faces";
  f.clauses.push_back(cell_clause("t", 2, {"a", "x", "b", "y", "c", "z"}, false));
  for (const char* v : {"a", "b", "c"}) f.clauses.push_back(vertex_clause(v, false));
  for (const char* v : {"x", "y", "z"}) f.clauses.push_back(vertex_clause(v, true));
  fix_tests(f);
  f.rhs.push_back(partition("t", {{"a", "x", "z"}, {"x", "b", "y"}, {"z", "y", "c"}, {"x", "y", "z"}}));
  s.after = {move_to_q(3)};
  return s;
}

Subdivision catmull_clark() {
  Subdivision s;
  s.name = "catmull_clark";
  s.records = {old_vertex_type(3)};
  // Face points: the centroid of each 2-cell's vertices.
  Transformation centroids;
  centroids.name = "face_points";
  centroids.n = 2;
  centroids.p = 1;
  {
    const Expr vs = incident_fold(0, 0, {"n", "sx", "sy", "sz"}, {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
                                  {accumulator("n") + 1.0, accumulator("sx") + item_field("px"),
                                   accumulator("sy") + item_field("py"), accumulator("sz") + item_field("pz")});
    Rule r;
    r.pattern = {any("f")};
    r.replacement = {Replacement::fuse_with({{"cx", fold_result(vs, "sx") / fold_result(vs, "n")},
                                             {"cy", fold_result(vs, "sy") / fold_result(vs, "n")},
                                             {"cz", fold_result(vs, "sz") / fold_result(vs, "n")}})};
    centroids.rules = {r};
  }
  // Old vertices: (F + 2 R + (n - 3) v) / n with F the mean face point around v and R
  // the mean midpoint of its edges, (v + mean neighbour) / 2.
  const Expr faces = incident_fold(0, 2, {"k", "fx", "fy", "fz"}, {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
                                   {accumulator("k") + 1.0, accumulator("fx") + item_field("cx"),
                                    accumulator("fy") + item_field("cy"), accumulator("fz") + item_field("cz")});
  const Expr nbs = fold(FoldOver::neighbors, 0, {"n", "sx", "sy", "sz"}, {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
                        {accumulator("n") + 1.0, accumulator("sx") + item_field("px"), accumulator("sy") + item_field("py"),
                         accumulator("sz") + item_field("pz")});
  const Expr n = fold_result(nbs, "n");
  std::vector<std::pair<std::string, Expr>> q;
  for (const char* a : {"x", "y", "z"}) {
    const Expr v = field(0, std::string("p") + a);
    const Expr F = fold_result(faces, std::string("f") + a) / fold_result(faces, "k");
    const Expr R = 0.5 * (v + fold_result(nbs, std::string("s") + a) / n);
    q.emplace_back(std::string("q") + a, (F + 2.0 * R + (n - 3.0) * v) / n);
  }
  q.emplace_back("edge_point", constant(false));
  s.before = {centroids, vertex_rule("catmull_clark_vertices", q)};
  s.edges = edge_points("catmull_clark_edges", 3, true, [](const Patch& p, const std::string& x) {
    const std::string c = "c" + x.substr(1);
    return 0.25 * (field(element(p, "a"), x) + field(element(p, "b"), x) + field(element(p, "f"), c) +
                   field(element(p, "g"), c));
  });
  s.face_size = 4;
  Patch& f = s.faces;
  f.name = "catmull_clark_faces";
  f.clauses.push_back(cell_clause("q", 2, {"a", "x", "b", "y", "c", "z", "d", "w"}, false));
  for (const char* v : {"a", "b", "c", "d"}) f.clauses.push_back(vertex_clause(v, false));
  for (const char* v : {"x", "y", "z", "w"}) f.clauses.push_back(vertex_clause(v, true));
  fix_tests(f);
  f.rhs.push_back(with_values(partition("q", {{"a", "x", "m", "w"}, {"x", "b", "y", "m"}, {"m", "y", "c", "z"}, {"w", "m", "z", "d"}},
                                        {}, "m"),
                              {{"px", field(0, "cx")}, {"py", field(0, "cy")}, {"pz", field(0, "cz")},
                               {"edge_point", constant(true)}}));
  s.after = {move_to_q(3)};
  return s;
}

Subdivision sierpinski(int embedding) {
  check_embedding(embedding, "sierpinski");
  Subdivision s;
  s.name = "sierpinski";
  s.closed = false;
  s.before = {vertex_rule("sierpinski_reset", {{"edge_point", constant(false)}})};
  s.edges = edge_points("sierpinski_edges", embedding, false, [](const Patch& p, const std::string& x) {
    return 0.5 * (field(element(p, "a"), x) + field(element(p, "b"), x));
  });
  Patch& f = s.faces;
  f.name = "sierpinski_faces";
  f.clauses.push_back(cell_clause("t", 2, {"a", "x", "b", "y", "c", "z"}, false));
  for (const char* v : {"a", "b", "c"}) f.clauses.push_back(vertex_clause(v, false));
  for (const char* v : {"x", "y", "z"}) f.clauses.push_back(vertex_clause(v, true));
  fix_tests(f);
  f.rhs.push_back(partition("t", {{"a", "x", "z"}, {"x", "b", "y"}, {"z", "y", "c"}}));
  return s;
}

Patch division(const std::string& flag) {
  TC_REQUIRE(!flag.empty(), ValueError, "division: the flag field needs a name");
  Patch p;
  p.name = "division";
  Clause c = cell_clause("c", 3, {}, false);
  c.test = field(0, flag);
  p.clauses.push_back(c);
  auto k_ = [](const char* x, int k) { return x + std::to_string(k % 4 + 1); };
  for (int k = 0; k < 4; ++k) {
    p.clauses.push_back(cell_clause(k_("f", k), 2, {k_("u", k), k_("w", k), k_("w", k + 1), k_("u", k + 1)}, false));
    p.incidences.push_back({k_("f", k), "c"});
  }
  for (int k = 0; k < 4; ++k) p.clauses.push_back(cell_clause(k_("e", k), 1, {k_("u", k), k_("w", k)}, false));
  // The corners are kept: the cells around share them.
  for (int k = 0; k < 4; ++k) p.clauses.push_back(cell_clause(k_("u", k), 0, {}, true));
  for (int k = 0; k < 4; ++k) p.clauses.push_back(cell_clause(k_("w", k), 0, {}, true));
  for (int k = 0; k < 4; ++k) {
    std::vector<std::pair<std::string, Expr>> values;
    for (const char* x : {"px", "py", "pz"})
      values.emplace_back(x, 0.5 * (field(element(p, k_("u", k)), x) + field(element(p, k_("w", k)), x)));
    p.rhs.push_back(with_values(split_edge(k_("e", k), k_("m", k)), values));
  }
  for (int k = 0; k < 4; ++k) p.rhs.push_back(split_face(k_("f", k), k_("m", k), k_("m", k + 1), k_("g", k)));
  p.rhs.push_back(split_volume("c", {"m1", "m2", "m3", "m4"}, "s", "c2"));
  p.rhs.push_back(set_values("c2", {{flag, constant(false)}}));
  p.rhs.push_back(set_values("c", {{flag, constant(false)}}));
  return p;
}

Patch death(int dimension, const std::string& flag) {
  TC_REQUIRE(dimension >= 1 && dimension <= 3, ValueError, "death: dimension = " << dimension << " (1 to 3)");
  Patch p;
  p.name = "death";
  Clause c = cell_clause("c", dimension, {}, false);
  c.test = field(0, flag);
  p.clauses.push_back(c);
  p.rhs.push_back(remove_cell("c"));
  return p;
}

Patch collapse(const std::string& flag) {
  Patch p;
  p.name = "collapse";
  Clause e = cell_clause("e", 1, {"a", "b"}, false);
  e.test = field(0, flag);
  p.clauses.push_back(e);
  // The ends are part of the match: two collapses sharing a vertex conflict.
  p.clauses.push_back(cell_clause("a", 0, {}, false));
  p.clauses.push_back(cell_clause("b", 0, {}, false));
  p.rhs.push_back(contract("e"));
  return p;
}

void refine(Complex& complex, const Subdivision& scheme, int levels, int threads) {
  TC_REQUIRE(levels >= 0, ValueError, scheme.name << ": levels = " << levels << " must be >= 0");
  TC_REQUIRE(complex.dimension() == 2, ValueError,
             scheme.name << ": needs a 2-complex (a surface), not a " << complex.dimension() << "-complex");
  for (const char* x : {"px", "py"})
    TC_REQUIRE(complex.fields(0).contains(x), ValueError, scheme.name << ": the vertices have no position " << x);
  {
    const auto view = complex.view();
    for (CellId f = 0; f < complex.count(2); ++f)
      TC_REQUIRE(static_cast<int>(view->faces(2).row_size(static_cast<std::size_t>(f))) == scheme.face_size, ValueError,
                 scheme.name << ": 2-cell " << f << " has " << view->faces(2).row_size(static_cast<std::size_t>(f))
                             << " sides; the scheme takes " << (scheme.face_size == 3 ? "triangles" : "quads") << " only");
    if (scheme.closed)
      for (CellId e = 0; e < complex.count(1); ++e)
        TC_REQUIRE(view->cofaces(1).row_size(static_cast<std::size_t>(e)) == 2, ValueError,
                   scheme.name << ": edge " << e << " is on the boundary; the scheme takes closed surfaces only");
  }
  for (const RecordType& r : scheme.records) complex.values().record_types().declare(r);
  if (!complex.fields(0).contains("edge_point")) complex.fields(0).add("edge_point", FieldType::boolean());
  ApplyOptions o;
  o.threads = threads;
  for (int level = 0; level < levels; ++level) {
    for (const Transformation& t : scheme.before) apply(complex, CompiledTransformation(t, complex), o);
    apply(complex, CompiledPatch(scheme.edges, complex), o);
    apply(complex, CompiledPatch(scheme.faces, complex), o);
    for (const Transformation& t : scheme.after) apply(complex, CompiledTransformation(t, complex), o);
  }
}

}  // namespace topocoll::pattern::models
