#include "topocoll/models/subdivision.hpp"

#include <cmath>
#include <memory>

#include "models/building_blocks.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll::models {

using namespace rewrite;
using namespace detail;

namespace {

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
  for (std::size_t k = 0; k < p.clauses.size(); ++k)
    p.clauses[k].test = at_element(p.clauses[k].test, static_cast<int>(k));
}

Transformation vertex_rule(std::string name, std::vector<std::pair<std::string, Expr>> values,
                           std::string type = "") {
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
  std::vector<Expr> step{accumulator("n") + 1.0, accumulator("sx") + item_field("px"),
                         accumulator("sy") + item_field("py"), accumulator("sz") + item_field("pz")};
  const Expr around = fold(FoldOver::neighbors, 0, acc, init, step);
  const Expr n = fold_result(around, "n");
  const Expr c = 0.375 + 0.25 * unary(Op::cos, (2.0 * 3.14159265358979323846) / n);
  const Expr beta = (0.625 - c * c) / n;
  std::vector<std::pair<std::string, Expr>> q;
  for (const char* a : {"x", "y", "z"})
    q.emplace_back(std::string("q") + a, (1.0 - n * beta) * field(0, std::string("p") + a) +
                                             beta * fold_result(around, std::string("s") + a));
  q.emplace_back("edge_point", constant(false));
  s.before = {vertex_rule("loop_vertices", q)};
  // Edge points from the edge's ends a, b and the opposite vertices c, d (added
  // below, with the positions).
  s.edges = edge_points("loop_edges", 3, true,
                        [](const Patch& p, const std::string& x) { return field(element(p, "a"), x); });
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
    const Expr vs = incident_fold(
        0, 0, {"n", "sx", "sy", "sz"}, {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
        {accumulator("n") + 1.0, accumulator("sx") + item_field("px"), accumulator("sy") + item_field("py"),
         accumulator("sz") + item_field("pz")});
    Rule r;
    r.pattern = {any("f")};
    r.replacement = {Replacement::fuse_with({{"cx", fold_result(vs, "sx") / fold_result(vs, "n")},
                                             {"cy", fold_result(vs, "sy") / fold_result(vs, "n")},
                                             {"cz", fold_result(vs, "sz") / fold_result(vs, "n")}})};
    centroids.rules = {r};
  }
  // Old vertices: (F + 2 R + (n - 3) v) / n with F the mean face point around v and R
  // the mean midpoint of its edges, (v + mean neighbour) / 2.
  const Expr faces = incident_fold(
      0, 2, {"k", "fx", "fy", "fz"}, {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
      {accumulator("k") + 1.0, accumulator("fx") + item_field("cx"), accumulator("fy") + item_field("cy"),
       accumulator("fz") + item_field("cz")});
  const Expr nbs = fold(FoldOver::neighbors, 0, {"n", "sx", "sy", "sz"},
                        {constant(0.0), constant(0.0), constant(0.0), constant(0.0)},
                        {accumulator("n") + 1.0, accumulator("sx") + item_field("px"),
                         accumulator("sy") + item_field("py"), accumulator("sz") + item_field("pz")});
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
  f.rhs.push_back(with_values(
      partition("q", {{"a", "x", "m", "w"}, {"x", "b", "y", "m"}, {"m", "y", "c", "z"}, {"w", "m", "z", "d"}},
                {}, "m"),
      {{"px", field(0, "cx")},
       {"py", field(0, "cy")},
       {"pz", field(0, "cz")},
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

void refine(Complex& complex, const Subdivision& scheme, int levels, int threads) {
  TC_REQUIRE(levels >= 0, ValueError, scheme.name << ": levels = " << levels << " must be >= 0");
  TC_REQUIRE(complex.dimension() == 2, ValueError,
             scheme.name << ": needs a 2-complex (a surface), not a " << complex.dimension() << "-complex");
  for (const char* x : {"px", "py"})
    TC_REQUIRE(complex.fields(0).contains(x), ValueError,
               scheme.name << ": the vertices have no position " << x);
  {
    const auto view = complex.view();
    for (CellId f = 0; f < complex.count(2); ++f)
      TC_REQUIRE(static_cast<int>(view->faces(2).row_size(static_cast<std::size_t>(f))) == scheme.face_size,
                 ValueError,
                 scheme.name << ": 2-cell " << f << " has "
                             << view->faces(2).row_size(static_cast<std::size_t>(f))
                             << " sides; the scheme takes " << (scheme.face_size == 3 ? "triangles" : "quads")
                             << " only");
    if (scheme.closed)
      for (CellId e = 0; e < complex.count(1); ++e)
        TC_REQUIRE(
            view->cofaces(1).row_size(static_cast<std::size_t>(e)) == 2, ValueError,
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

}  // namespace topocoll::models
