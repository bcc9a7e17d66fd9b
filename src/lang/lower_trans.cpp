// `trans <n,p> name [options] = { rules }` lowered to a rewrite::Transformation.
#include <cmath>
#include <functional>

#include "lang/gbf.hpp"
#include "lang/lower.hpp"

namespace topocoll::lang::detail {

namespace ir = topocoll::rewrite;
using K = ast::Expr::Kind;

namespace {

/// The pattern elements an expression reads (its field and cell nodes).
void elements_read(const ir::Expr& e, std::set<int>& out) {
  if (!e) return;
  using NK = ir::ExprNode::Kind;
  if (e->kind == NK::field || e->kind == NK::cell || e->kind == NK::fold || e->kind == NK::present)
    out.insert(e->element);
  for (const auto& a : e->args) elements_read(a, out);
}

/// <n> alone: p = n - 1 (cells sharing a face) for n > 0, p = 1 (vertices joined by an
/// edge) for n = 0; no <n,p> at all: <0,1>, or <2,1> in a program with a GBF (its
/// positions are 2-cells, neighbours along a generator share an edge).
std::pair<int, int> neighbourhood(const ast::Decl& d, const ProgramScope& program) {
  if (d.n < 0 && !program.gbfs.empty()) return {2, 1};
  const int n = d.n < 0 ? 0 : d.n;
  const int p = d.p >= 0 ? d.p : (n > 0 ? n - 1 : 1);
  return {n, p};
}

class TransformationLowering {
 public:
  TransformationLowering(const ast::Decl& d, const ProgramScope& program) : d_(d), program_(program) {}

  ir::Transformation run() {
    ir::Transformation t;
    t.name = d_.name;
    std::tie(t.n, t.p) = neighbourhood(d_, program_);
    if (t.n > 3 || t.p > 3 || t.n == t.p)
      fail(d_.span, "<" + std::to_string(t.n) + "," + std::to_string(t.p) +
                        ">: n and p are dimensions from 0 to 3, and p differs from n");
    for (const auto& o : d_.options) {
      if (t.parameters.contains(o.name)) fail(o.span, "option '" + o.name + "' is declared twice");
      // A bare option ([genNb]) has no default: 0 until a call gives it.
      t.parameters[o.name] = o.value ? constant_value(o.value, program_) : Value{0.0};
    }
    for (std::size_t r = 0; r < d_.rules.size(); ++r) t.rules.push_back(rule(d_.rules[r], r, t));
    if (t.rules.empty()) fail(d_.name_span, "transformation '" + d_.name + "' has no rule");
    return t;
  }

 private:
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(*program_.source, span, message);
  }

  ir::Rule rule(const ast::PathRule& pr, std::size_t index, const ir::Transformation& t) {
    RuleScope scope;
    scope.where = "transformation '" + d_.name + "', rule " +
                  (pr.name.empty() ? std::to_string(index + 1) : "'" + pr.name + "'");
    for (const auto& [name, _] : t.parameters) scope.parameters.insert(name);
    ir::Rule r;
    r.name = pr.name;
    Env env;
    // x:T, or a guard T(x): the element's record type.
    std::vector<std::string> types;
    std::vector<std::vector<ast::ExprPtr>> guards(pr.pattern.size());
    std::vector<TypeTest> tests;
    for (std::size_t k = 0; k < pr.pattern.size(); ++k) {
      types.push_back(pr.pattern[k].type);
      for (const auto& g : pr.pattern[k].guards)
        if (ast::ExprPtr rest = take_type_tests(g, program_, tests)) guards[k].push_back(rest);
    }
    for (const TypeTest& t : tests) {
      std::size_t k = 0;
      while (k < pr.pattern.size() && pr.pattern[k].name != t.cell) ++k;
      if (k == pr.pattern.size())
        fail(t.span, scope.where + ": " + t.type + "(" + t.cell + ") tests '" + t.cell +
                         "', which is not an element of this path");
      if (!types[k].empty() && types[k] != t.type)
        fail(t.span, scope.where + ": '" + t.cell + "' is typed " + types[k] + " and tested as " + t.type);
      types[k] = t.type;
    }
    for (std::size_t k = 0; k < pr.pattern.size(); ++k) {
      const ast::PatternElement& pe = pr.pattern[k];
      const std::string& type = types[k];
      if (!pe.direction.empty() && !direction_of(pe.direction))
        fail(pe.span, scope.where + ": the directional neighbour |" + pe.direction +
                          (program_.gbfs.empty()
                               ? std::string("> needs a GBF (gbf G = <...>;;); <n,p> transformations use ','")
                               : "> names no generator of a GBF of this program"));
      if (!pe.alias.empty())
        fail(pe.span, scope.where + ": 'as' names a repeated sub-path, which rules on complexes do not bind");
      if (!type.empty() && !program_.records.contains(type)) {
        std::vector<std::string> names;
        for (const auto& [n, _] : program_.records) names.push_back(n);
        fail(pe.span, scope.where + ": unknown record type '" + type + "'" + did_you_mean(type, names));
      }
      if (!pe.name.empty()) {
        if (env.contains(pe.name))
          fail(pe.span, scope.where + ": the pattern variable '" + pe.name +
                            "' is used twice in this path (path patterns are linear)");
        Val v;
        v.kind = Val::Kind::element;
        v.element = static_cast<int>(k);
        env.emplace(pe.name, v);
      }
      scope.element_names.push_back(pe.name);
      scope.element_types.push_back(type);
    }
    ExprLowering lowering(program_, scope);
    std::vector<ir::Expr> rule_guards;
    for (std::size_t k = 0; k < pr.pattern.size(); ++k) {
      const ast::PatternElement& pe = pr.pattern[k];
      const std::string& type = types[k];
      ir::Element el;
      el.name = pe.name;
      el.symbol = pe.symbol;
      el.record_type = type;
      std::vector<ir::Expr> tests;
      // x:State: the state's record type, and its fixed fields at their values.
      if (const auto it = program_.state_fields.find(type); it != program_.state_fields.end())
        for (const auto& [field, value] : it->second)
          tests.push_back(ir::eq(ir::field(static_cast<int>(k), field), ir::constant(value)));
      if (pe.literal && pe.literal->kind == ast::Expr::Kind::undef) {
        tests.push_back(
            ir::negation(ir::present(static_cast<int>(k), scope.value_field)));  // an empty position
      } else if (pe.literal) {
        const Val lit = lowering.lower(pe.literal, env);
        tests.push_back(
            ir::eq(ir::field(static_cast<int>(k), scope.value_field), lowering.scalar(lit, pe.literal)));
      }
      for (const auto& g : guards[k]) {
        const ir::Expr test = lowering.scalar(lowering.lower(g, env), g);
        std::set<int> read;
        elements_read(test, read);
        // A guard that reads only its own element tests it while the path is
        // extended; one reading others is checked on the whole match.
        if (read.empty() || (read.size() == 1 && *read.begin() == static_cast<int>(k)))
          tests.push_back(test);
        else
          rule_guards.push_back(test);
      }
      if (!pe.direction.empty()) rule_guards.push_back(direction_guard(pe.direction, static_cast<int>(k)));
      for (const auto& test : tests) el.test = el.test ? ir::all_of(el.test, test) : test;
      if (pe.repeat) el = ir::repeated(el, pe.repeat == '+' ? 1 : 0);
      r.pattern.push_back(std::move(el));
    }
    for (const auto& g : rule_guards) r.guard = r.guard ? ir::all_of(r.guard, g) : g;
    if (pr.rate) r.rate = rate(pr.rate);
    if (pr.replacement.size() != pr.pattern.size())
      fail(Span::cover(pr.replacement.front()->span, pr.replacement.back()->span),
           scope.where + ": the replacement has " + std::to_string(pr.replacement.size()) + " value" +
               (pr.replacement.size() == 1 ? "" : "s") + " for a pattern of " +
               std::to_string(pr.pattern.size()) + " element" + (pr.pattern.size() == 1 ? "" : "s") +
               " (element i of the path takes value i of the replacement)");
    for (std::size_t k = 0; k < pr.replacement.size(); ++k)
      r.replacement.push_back(replacement(lowering, pr.replacement[k], static_cast<int>(k), env, scope));
    return r;
  }

  /// The GBF and displacement a direction names (the first GBF that has its generators).
  std::optional<std::pair<const GbfType*, std::array<int, 2>>> direction_of(const std::string& text) const {
    for (const GbfType& g : program_.gbfs)
      if (const auto d = displacement(g, text)) return std::pair{&g, *d};
    return std::nullopt;
  }

  /// x |d> y: y's coordinates are x's moved by d (wrapped along a cyclic generator).
  ir::Expr direction_guard(const std::string& text, int k) const {
    const auto [g, d] = *direction_of(text);
    ir::Expr all;
    for (std::size_t c = 0; c < 2; ++c) {
      const std::string& coordinate = g->generators[c];
      const ir::Expr moved = ir::field(k - 1, coordinate) + ir::constant(std::int64_t{d[c]});
      ir::Expr target = moved;
      if (const int period = g->period[c]; period > 0) {
        const ir::Expr n = ir::constant(std::int64_t{period});
        target = ir::select(ir::ge(moved, n), moved - n,
                            ir::select(ir::lt(moved, ir::constant(std::int64_t{0})), moved + n, moved));
      }
      const ir::Expr same = ir::eq(ir::field(k, coordinate), target);
      all = all ? ir::all_of(all, same) : same;
    }
    return all;
  }

  double rate(const ast::ExprPtr& e) const {
    const Value v = constant_value(e, program_);
    double x = -1;
    if (const auto* d = std::get_if<double>(&v)) x = *d;
    if (const auto* i = std::get_if<std::int64_t>(&v)) x = static_cast<double>(*i);
    if (!(x >= 0) || !std::isfinite(x)) fail(e->span, "a rule's rate is a finite number >= 0");
    return x;
  }

  ir::Replacement replacement(ExprLowering& lowering, const ast::ExprPtr& e, int k, const Env& env,
                              const RuleScope& scope) {
    const Val v = lowering.lower(e, env);
    std::vector<std::string> absent;
    auto assignments = [&](const Val& rec) {
      std::vector<std::pair<std::string, ir::Expr>> out;
      for (const auto& [n, x] : rec.fields) {
        if (is_undef(x) && !program_.cell_fields.contains(n)) {  // {f = <undef>}: f goes absent
          absent.push_back(n);
          continue;
        }
        if (x.kind == Val::Kind::record || x.kind == Val::Kind::fusion || x.kind == Val::Kind::closure)
          fail(e->span,
               scope.where + ": field '" + n +
                   "' would hold a record or a function; fields hold numbers, bools, symbols and cells");
        out.emplace_back(n, x.kind == Val::Kind::cell ? x.e : lowering.scalar(x, e));
      }
      return out;
    };
    switch (v.kind) {
      case Val::Kind::element:
        return v.element == k ? ir::Replacement::keep_value() : ir::Replacement::copy_of(v.element);
      case Val::Kind::fusion:
        if (v.element != k)
          fail(e->span, scope.where + ": " + scope.element_names[static_cast<std::size_t>(v.element)] +
                            " + {...} replaces element " + std::to_string(k + 1) +
                            ": a fusion rewrites the element it starts from (write it at position " +
                            std::to_string(v.element + 1) + ")");
        {
          ir::Replacement r = ir::Replacement::fuse_with(assignments(v));
          r.absent = std::move(absent);
          return r;
        }
      case Val::Kind::record:
        return ir::Replacement::new_record(assignments(v));
      default:
        if (is_undef(v)) {  // <undef>: the value goes absent (an empty position)
          ir::Replacement r = ir::Replacement::fuse_with({});
          r.absent = {scope.value_field};
          return r;
        }
        return ir::Replacement::value(lowering.scalar(v, e));
    }
  }

  const ast::Decl& d_;
  const ProgramScope& program_;
};

}  // namespace

rewrite::Transformation lower_transformation(const ast::Decl& d, const ProgramScope& program) {
  return TransformationLowering(d, program).run();
}

}  // namespace topocoll::lang::detail
