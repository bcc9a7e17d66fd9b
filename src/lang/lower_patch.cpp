// `patch name [options] = { clauses => new cells }` lowered to a rewrite::Patch.
//
// The left-hand side maps directly onto the IR's clauses and incidences. The
// right-hand side lists the cells that replace the matched ones; the IR lists map
// operations instead, so the lowering recognises what the new cells do:
//   * an identification: a new cell whose cofaces are cofaces(a, b) merges the
//     boundary cells a and b (the seed's surgery); the other new cells name the pairs
//     of their faces merged with them (unmatched_cofaces(x, y)) and give their values;
//   * nothing on the right: the matched cells that are not kept (~) are removed;
//   * a matched cell with a value (c:[{...}]): its fields are set;
//   * new cells that cut matched cells into parts: the splits (lower_refine.cpp).
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "lang/lower.hpp"

namespace topocoll::lang::detail {

namespace ir = topocoll::rewrite;
using K = ast::Expr::Kind;

namespace {

class PatchLowering {
 public:
  PatchLowering(const ast::Decl& d, const ProgramScope& program) : d_(d), program_(program) {}

  ir::Patch run() {
    if (d_.patch_rules.size() != 1)
      fail(d_.name_span, "patch '" + d_.name + "' has " + std::to_string(d_.patch_rules.size()) +
                             " rules; topocoll's patches have one rule each (declare one patch per rule)");
    const ast::PatchRule& r = d_.patch_rules.front();
    ir::Patch p;
    p.name = d_.name;
    patch_ = &p;
    for (const auto& o : d_.options)
      p.parameters[o.name] = o.value ? constant_value(o.value, program_) : Value{0.0};
    scope_.where = "patch '" + d_.name + "'";
    for (const auto& [n, _] : p.parameters) scope_.parameters.insert(n);
    clauses(r, p);
    ExprLowering lowering(program_, scope_);
    std::vector<ast::ExprPtr> guards;
    for (const auto& g : r.guards) {
      std::vector<TypeTest> tests;
      if (ast::ExprPtr rest = take_type_tests(g, program_, tests)) guards.push_back(rest);
      for (const TypeTest& t : tests) type_clause(t);
    }
    for (const auto& g : guards) {
      const ir::Expr e = lowering.scalar(lowering.lower(g, env_), g);
      p.predicate = p.predicate ? ir::all_of(p.predicate, e) : e;
    }
    right_hand_side(r, p, lowering);
    derive_near(p);
    return p;
  }

 private:
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(*program_.source, span, message);
  }

  int index_of(const std::string& name) const {
    const auto it = std::find(scope_.element_names.begin(), scope_.element_names.end(), name);
    return it == scope_.element_names.end() ? -1 : static_cast<int>(it - scope_.element_names.begin());
  }

  void clauses(const ast::PatchRule& r, ir::Patch& p) {
    std::vector<const ast::PatchClause*> order;
    for (const auto& c : r.clauses) {
      const int k = index_of(c.name);
      if (k < 0) {
        scope_.element_names.push_back(c.name);
        scope_.element_types.emplace_back();
        ir::Clause ic;
        ic.name = c.name;
        ic.dim = -1;
        p.clauses.push_back(ic);
        Val v;
        v.kind = Val::Kind::element;
        v.element = static_cast<int>(p.clauses.size() - 1);
        env_.emplace(c.name, v);
      }
      order.push_back(&c);
    }
    ExprLowering lowering(program_, scope_);
    for (const ast::PatchClause* c : order) {
      const int k = index_of(c->name);
      ir::Clause& ic = p.clauses[static_cast<std::size_t>(k)];
      ic.keep = ic.keep || c->keep;
      for (const auto& a : c->attrs) attribute(a, k, ic, lowering);
    }
    // Dimensions implied through chains of incidences: repeat until none is learnt.
    for (bool learnt = true; learnt;) {
      learnt = false;
      for (ir::Clause& ic : p.clauses)
        if (ic.dim < 0 && (ic.dim = implied_dimension(ic, r, p)) >= 0) learnt = true;
    }
    for (std::size_t k = 0; k < p.clauses.size(); ++k) {
      ir::Clause& ic = p.clauses[k];
      if (ic.dim < 0)
        fail(r.span, scope_.where + ": the dimension of clause '" + ic.name + "' is not given (write " +
                         ic.name + ":[dim=...]) and its incidences do not imply it");
    }
    derive_vertices(r, p);
    for (const auto& inc : r.incidences) {
      if (implied_.contains({inc.lower, inc.upper})) continue;
      const ir::Clause& lo = p.clauses[static_cast<std::size_t>(index_of(inc.lower))];
      const ir::Clause& up = p.clauses[static_cast<std::size_t>(index_of(inc.upper))];
      if (lo.dim >= up.dim)
        fail(inc.span, scope_.where + ": '" + inc.lower + " < " + inc.upper + "' says a " +
                           std::to_string(lo.dim) + "-cell is a face of a " + std::to_string(up.dim) +
                           "-cell");
      p.incidences.push_back({inc.lower, inc.upper});
    }
  }

  /// Planner hints read off the guard: each conjunct dist(a, b) < r (after
  /// inlining: the square root of the squared differences of px, py and pz, or the
  /// squares alone against r^2) says that a and b are within r, which the matcher
  /// finds from a grid of buckets instead of trying every pair; two polygons whose
  /// vertices pair up within r have their centroids within r too (the centroid is
  /// the mean of the vertices). The guard still decides every match exactly.
  void derive_near(ir::Patch& p) const {
    std::vector<ir::Expr> conjuncts;
    collect_conjuncts(p.predicate, conjuncts);
    std::map<std::pair<std::string, std::string>, double> within;
    for (const ir::Expr& c : conjuncts) {
      if (c->kind != ir::ExprNode::Kind::binary || (c->op != ir::Op::lt && c->op != ir::Op::le)) continue;
      const std::optional<double> bound = constant_of(c->args[1]);
      if (!bound || !(*bound > 0) || !std::isfinite(*bound)) continue;
      bool squared = true;
      ir::Expr sum = c->args[0];
      if (sum->kind == ir::ExprNode::Kind::unary && sum->op == ir::Op::sqrt)
        sum = sum->args[0], squared = false;
      const auto pair = distance_between(sum);
      if (!pair) continue;
      const std::string& a = p.clauses[static_cast<std::size_t>(pair->first)].name;
      const std::string& b = p.clauses[static_cast<std::size_t>(pair->second)].name;
      const double radius = squared ? std::sqrt(*bound) : *bound;
      p.near.push_back({a, b, radius});
      within[{a, b}] = radius;
      within[{b, a}] = radius;
    }
    for (const ir::Clause& x : p.clauses)
      for (const ir::Clause& y : p.clauses) {
        if (&x >= &y || x.vertices.empty() || x.vertices.size() != y.vertices.size()) continue;
        double radius = 0;
        for (std::size_t k = 0; k < x.vertices.size() && radius >= 0; ++k) {
          const auto it = within.find({x.vertices[k], y.vertices[k]});
          radius = it == within.end() ? -1 : std::max(radius, it->second);
        }
        if (radius > 0) p.near.insert(p.near.begin(), {x.name, y.name, radius});
      }
  }

  static void collect_conjuncts(const ir::Expr& e, std::vector<ir::Expr>& out) {
    if (!e) return;
    if (e->kind == ir::ExprNode::Kind::binary && e->op == ir::Op::logical_and) {
      collect_conjuncts(e->args[0], out);
      collect_conjuncts(e->args[1], out);
    } else {
      out.push_back(e);
    }
  }

  static std::optional<double> constant_of(const ir::Expr& e) {
    using NK = ir::ExprNode::Kind;
    if (e->kind == NK::constant) {
      if (const auto* d = std::get_if<double>(&e->value)) return *d;
      if (const auto* i = std::get_if<std::int64_t>(&e->value)) return static_cast<double>(*i);
      return std::nullopt;
    }
    if (e->kind != NK::binary) return std::nullopt;
    const auto a = constant_of(e->args[0]), b = constant_of(e->args[1]);
    if (!a || !b) return std::nullopt;
    switch (e->op) {
      case ir::Op::add:
        return *a + *b;
      case ir::Op::sub:
        return *a - *b;
      case ir::Op::mul:
        return *a * *b;
      case ir::Op::div:
        return *b == 0 ? std::nullopt : std::optional<double>(*a / *b);
      default:
        return std::nullopt;
    }
  }

  /// (a, b) when e is (a.px - b.px)^2 + (a.py - b.py)^2 + (a.pz - b.pz)^2, in any
  /// order of terms and of each difference.
  static std::optional<std::pair<int, int>> distance_between(const ir::Expr& e) {
    using NK = ir::ExprNode::Kind;
    std::vector<ir::Expr> terms;
    std::vector<ir::Expr> stack{e};
    while (!stack.empty()) {
      const ir::Expr t = stack.back();
      stack.pop_back();
      if (t->kind == NK::binary && t->op == ir::Op::add) {
        stack.push_back(t->args[0]);
        stack.push_back(t->args[1]);
      } else {
        terms.push_back(t);
      }
    }
    std::set<std::string> axes;
    std::optional<std::pair<int, int>> pair;
    for (const ir::Expr& t : terms) {
      if (t->kind != NK::binary || t->op != ir::Op::mul) return std::nullopt;
      const ir::Expr& d = t->args[0];
      if (ir::to_string(d) != ir::to_string(t->args[1])) return std::nullopt;
      if (d->kind != NK::binary || d->op != ir::Op::sub) return std::nullopt;
      const ir::Expr &u = d->args[0], &v = d->args[1];
      if (u->kind != NK::field || v->kind != NK::field || u->name != v->name || u->element == v->element)
        return std::nullopt;
      const std::pair<int, int> here{std::min(u->element, v->element), std::max(u->element, v->element)};
      if (pair && *pair != here) return std::nullopt;
      pair = here;
      if (!axes.insert(u->name).second) return std::nullopt;
    }
    if (axes != std::set<std::string>{"px", "py", "pz"}) return std::nullopt;
    return pair;
  }

  /// A 2-cell's vertices in the order of its edges, from the chains that give each
  /// edge's ends (v11 < e11 > v12 < e12 > ...): vertex k is where edge k starts, the
  /// end it shares with edge k - 1. The IR then matches the polygon at once, and the
  /// incidences this implies are not checked again.
  void derive_vertices(const ast::PatchRule& r, ir::Patch& p) {
    for (ir::Clause& c : p.clauses) {
      if (c.dim != 2 || c.faces.size() < 3 || !c.vertices.empty()) continue;
      std::vector<std::vector<std::string>> ends(c.faces.size());
      for (std::size_t k = 0; k < c.faces.size(); ++k)
        for (const auto& inc : r.incidences)
          if (inc.upper == c.faces[k] && p.clauses[static_cast<std::size_t>(index_of(inc.lower))].dim == 0)
            ends[k].push_back(inc.lower);
      std::vector<std::string> vertices;
      for (std::size_t k = 0; k < c.faces.size(); ++k) {
        const auto& here = ends[k];
        const auto& before = ends[(k + c.faces.size() - 1) % c.faces.size()];
        for (const auto& v : here)
          if (here.size() == 2 && std::find(before.begin(), before.end(), v) != before.end()) {
            vertices.push_back(v);
            break;
          }
      }
      if (vertices.size() != c.faces.size()) continue;  // the chains do not close the polygon
      c.vertices = vertices;
      for (std::size_t k = 0; k < c.faces.size(); ++k)
        for (const auto& v : ends[k]) implied_.insert({v, c.faces[k]});
    }
  }

  /// A clause without dim=: one below a clause it is a face of, or one above a face.
  int implied_dimension(const ir::Clause& c, const ast::PatchRule& r, const ir::Patch& p) const {
    for (const auto& other : p.clauses) {
      if (other.dim < 0) continue;
      const auto& list = other.faces;
      if (std::find(list.begin(), list.end(), c.name) != list.end()) return other.dim - 1;
    }
    for (const auto& inc : r.incidences) {
      if (inc.upper == c.name) {
        const auto& lo = p.clauses[static_cast<std::size_t>(index_of(inc.lower))];
        if (lo.dim >= 0) return lo.dim + 1;
      }
      if (inc.lower == c.name) {
        const auto& up = p.clauses[static_cast<std::size_t>(index_of(inc.upper))];
        if (up.dim >= 0) return up.dim - 1;
      }
    }
    return -1;
  }

  void attribute(const ast::ClauseAttr& a, int k, ir::Clause& ic, ExprLowering& lowering) {
    switch (a.kind) {
      case ast::ClauseAttr::Kind::dim:
        if (a.dim < 0 || a.dim > 3)
          fail(a.span, scope_.where + ": dim = " + std::to_string(a.dim) + " (0 to 3)");
        if (ic.dim >= 0 && ic.dim != a.dim)
          fail(a.span, scope_.where + ": clause '" + ic.name + "' is given two dimensions");
        ic.dim = a.dim;
        return;
      case ast::ClauseAttr::Kind::faces:
      case ast::ClauseAttr::Kind::cofaces: {
        for (std::size_t i = 0; i < a.names.size(); ++i)
          if (index_of(a.names[i]) < 0)
            fail(a.name_spans[i], scope_.where + ": '" + a.names[i] + "' is not a clause of this patch" +
                                      did_you_mean(a.names[i], scope_.element_names));
        auto& list = a.kind == ast::ClauseAttr::Kind::faces ? ic.faces : ic.cofaces;
        list = a.names;
        return;
      }
      case ast::ClauseAttr::Kind::type:
        if (!program_.records.contains(a.type)) {
          std::vector<std::string> names;
          for (const auto& [n, _] : program_.records) names.push_back(n);
          fail(a.span, scope_.where + ": unknown record type '" + a.type + "'" + did_you_mean(a.type, names));
        }
        ic.record_type = a.type;
        scope_.element_types[static_cast<std::size_t>(k)] = a.type;
        return;
      case ast::ClauseAttr::Kind::test: {
        // The IR's boundary test, spelt as a predicate on the clause.
        if (a.test->kind == K::call && a.test->args.size() == 2 && a.test->args[0]->kind == K::name &&
            a.test->args[0]->text == "on_boundary") {
          ic.on_boundary = true;
          return;
        }
        std::vector<TypeTest> tests;
        const ast::ExprPtr rest = take_type_tests(a.test, program_, tests);
        for (const TypeTest& t : tests) type_clause(t);
        if (!rest) return;
        const ir::Expr e = lowering.scalar(lowering.lower(rest, env_), rest);
        ic.test = ic.test ? ir::all_of(ic.test, e) : e;
        return;
      }
    }
  }

  /// T(x) in a clause's test or a guard: clause x has record type T.
  void type_clause(const TypeTest& t) {
    const int k = index_of(t.cell);
    if (k < 0)
      fail(t.span, scope_.where + ": " + t.type + "(" + t.cell + ") tests '" + t.cell +
                       "', which is not a clause of this patch" + did_you_mean(t.cell, scope_.element_names));
    auto& type = scope_.element_types[static_cast<std::size_t>(k)];
    if (!type.empty() && type != t.type)
      fail(t.span, scope_.where + ": '" + t.cell + "' is typed " + type + " and tested as " + t.type);
    type = t.type;
    patch_->clauses[static_cast<std::size_t>(k)].record_type = t.type;
  }

  /// The two cells an argument list names (cofaces(a, b), unmatched_cofaces(a, b)).
  std::pair<std::string, std::string> pair_named(const ast::ExprPtr& call, const char* function) const {
    if (call->kind != K::call || call->args[0]->kind != K::name || call->args[0]->text != function ||
        call->args.size() != 3 || call->args[1]->kind != K::name || call->args[2]->kind != K::name)
      fail(call->span, scope_.where + ": expected " + function + "(a, b) with two matched cells");
    const std::string a = call->args[1]->text, b = call->args[2]->text;
    for (const auto* x : {&a, &b})
      if (index_of(*x) < 0)
        fail(call->span, scope_.where + ": '" + *x + "' is not a clause of this patch" +
                             did_you_mean(*x, scope_.element_names));
    return {a, b};
  }

  void right_hand_side(const ast::PatchRule& r, ir::Patch& p, ExprLowering& lowering) {
    const ast::FreshCell* top = nullptr;
    for (const auto& c : r.rhs)
      if (c.fresh && c.cofaces && c.cofaces->whole) top = &c;
    if (top) return identification(r, *top, p, lowering);
    if (std::any_of(r.rhs.begin(), r.rhs.end(), [](const ast::FreshCell& c) { return c.fresh; })) {
      const RefineContext cx{*program_.source, scope_.where,
                             [&](const ast::FreshCell& c) { return values(c, lowering); }};
      return lower_refinement(r, p, cx);
    }
    for (const auto& c : r.rhs) {
      const int k = index_of(c.name);
      if (k < 0)
        fail(c.span, scope_.where + ": '" + c.name + "' is not a clause of this patch" +
                         did_you_mean(c.name, scope_.element_names));
      if (c.faces || c.cofaces || c.dim)
        fail(c.span, scope_.where + ": a matched cell keeps its incidences; give it only a value");
      p.rhs.push_back(ir::set_values(c.name, values(c, lowering)));
      p.clauses[static_cast<std::size_t>(k)].keep = true;
    }
    if (r.rhs.empty()) {
      std::vector<const ir::Clause*> removed;
      for (const auto& c : p.clauses)
        if (!c.keep) removed.push_back(&c);
      std::stable_sort(removed.begin(), removed.end(), [](auto* a, auto* b) { return a->dim > b->dim; });
      for (const auto* c : removed) p.rhs.push_back(ir::remove_cell(c->name));
      if (removed.empty())
        fail(r.span, scope_.where + ": nothing after '=>' removes the matched cells, but all are kept (~)");
    }
  }

  std::vector<std::pair<std::string, ir::Expr>> values(const ast::FreshCell& c, ExprLowering& lowering) {
    std::vector<std::pair<std::string, ir::Expr>> out;
    if (!c.value) return out;
    const Val v = lowering.lower(c.value, env_);
    if (v.kind != Val::Kind::record && v.kind != Val::Kind::fusion)
      fail(c.value->span, scope_.where + ": the value of cell " + c.name + " is a record {field = ...}");
    for (const auto& [n, x] : v.fields)
      out.emplace_back(n, x.kind == Val::Kind::cell ? x.e : lowering.scalar(x, c.value));
    return out;
  }

  void identification(const ast::PatchRule& r, const ast::FreshCell& top, ir::Patch& p,
                      ExprLowering& lowering) {
    const auto [a, b] = pair_named(top.cofaces->whole, "cofaces");
    for (const std::string& x : {a, b}) {
      ir::Clause& c = p.clauses[static_cast<std::size_t>(index_of(x))];
      if (c.keep) fail(top.span, scope_.where + ": '" + x + "' is merged, so it cannot be kept (~)");
      c.on_boundary = true;  // only boundary cells can be sewn together
    }
    ir::PatchOp op = ir::merge(a, b);
    std::set<std::string> paired{a, b};
    if (auto v = values(top, lowering); !v.empty()) op.values.emplace_back(a, std::move(v));
    for (const auto& c : r.rhs) {
      if (&c == &top) continue;
      if (!c.fresh || !c.cofaces || c.cofaces->appended.empty())
        fail(c.span, scope_.where +
                         ": in an identification every other new cell names the pair it merges: "
                         "cofaces = (...) @ unmatched_cofaces(x, y)");
      const auto [x, y] = pair_named(c.cofaces->appended.back(), "unmatched_cofaces");
      for (const std::string& z : {x, y})
        if (!paired.insert(z).second) fail(c.span, scope_.where + ": '" + z + "' is merged twice");
      if (auto v = values(c, lowering); !v.empty()) op.values.emplace_back(x, std::move(v));
    }
    p.rhs.push_back(std::move(op));
  }

  const ast::Decl& d_;
  const ProgramScope& program_;
  RuleScope scope_;
  ir::Patch* patch_ = nullptr;  ///< the patch being built
  Env env_;
  std::set<std::pair<std::string, std::string>> implied_;  ///< (vertex, edge) incidences a polygon implies
};

}  // namespace

rewrite::Patch lower_patch(const ast::Decl& d, const ProgramScope& program) {
  return PatchLowering(d, program).run();
}

}  // namespace topocoll::lang::detail
