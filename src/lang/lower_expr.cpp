#include <cmath>
#include <limits>
#include <sstream>

#include "lang/lower.hpp"

namespace topocoll::lang::detail {

using ast::Expr;
using K = ast::Expr::Kind;
namespace ir = topocoll::rewrite;

namespace {

constexpr int max_inline_depth = 64;

const std::map<std::string, ir::Op, std::less<>> unary_builtins{
    {"sqrt", ir::Op::sqrt}, {"abs", ir::Op::abs}, {"exp", ir::Op::exp},       {"log", ir::Op::log},
    {"cos", ir::Op::cos},   {"sin", ir::Op::sin}, {"float", ir::Op::to_float}};
const std::map<std::string, ir::Op, std::less<>> binary_builtins{{"min", ir::Op::min}, {"max", ir::Op::max}};
const std::map<std::string, ir::FoldOver, std::less<>> fold_builtins{
    {"neighborsfold", ir::FoldOver::neighbors},
    {"facesfold", ir::FoldOver::faces},
    {"cofacesfold", ir::FoldOver::cofaces},
    {"verticesfold", ir::FoldOver::incident}};  // topocoll extension: the vertices of a cell

Val scalar_val(ir::Expr e) {
  Val v;
  v.kind = Val::Kind::scalar;
  v.e = std::move(e);
  return v;
}

Val cell_val(ir::Expr e) {
  Val v;
  v.kind = Val::Kind::cell;
  v.e = std::move(e);
  return v;
}

const char* kind_name(Val::Kind k) {
  switch (k) {
    case Val::Kind::scalar:
      return "a number";
    case Val::Kind::element:
      return "a pattern variable";
    case Val::Kind::cell:
      return "a cell";
    case Val::Kind::item:
      return "a visited cell";
    case Val::Kind::record:
      return "a record";
    case Val::Kind::fusion:
      return "a fused record";
    case Val::Kind::closure:
      return "a function";
    case Val::Kind::self:
      return "the collection (self)";
  }
  return "?";
}

}  // namespace

void ExprLowering::fail(Span span, const std::string& message) const {
  throw SyntaxError(*program_.source, span, rule_.where.empty() ? message : rule_.where + ": " + message);
}

rewrite::Expr ExprLowering::scalar(const Val& v, const ast::ExprPtr& at) {
  switch (v.kind) {
    case Val::Kind::scalar:
      return v.e;
    case Val::Kind::element:
      return ir::field(v.element, rule_.value_field);
    case Val::Kind::cell:
      return ir::cell_field(v.e, rule_.value_field);
    case Val::Kind::item:
      return ir::item_field(rule_.value_field);
    default:
      fail(at->span, std::string("expected a number, a bool or a symbol here, found ") + kind_name(v.kind));
  }
}

rewrite::Expr ExprLowering::stored(const Val& v, const ast::ExprPtr& at) {
  if (v.kind == Val::Kind::cell) return v.e;
  if (v.kind == Val::Kind::item) return ir::item_cell();
  return scalar(v, at);
}

rewrite::Expr ExprLowering::cell_of(const Val& v) const {
  switch (v.kind) {
    case Val::Kind::element:
      return ir::cell(v.element);
    case Val::Kind::cell:
      return v.e;
    case Val::Kind::item:
      return ir::item_cell();
    default:
      return nullptr;
  }
}

bool ExprLowering::is_cell(const Val& v) const {
  if (v.kind == Val::Kind::element || v.kind == Val::Kind::cell || v.kind == Val::Kind::item) return true;
  return false;
}

std::vector<std::string> ExprLowering::visible_names(const Env& env) const {
  std::vector<std::string> names;
  for (const auto& [n, _] : env) names.push_back(n);
  for (const auto& [n, _] : program_.functions) names.push_back(n);
  for (const auto& [n, _] : program_.constants) names.push_back(n);
  for (const auto& n : rule_.parameters) names.push_back(n);
  for (const auto& [n, _] : unary_builtins) names.push_back(n);
  for (const auto& [n, _] : binary_builtins) names.push_back(n);
  for (const auto& [n, _] : fold_builtins) names.push_back(n);
  return names;
}

Val ExprLowering::lower(const ast::ExprPtr& ep, const Env& env) {
  // Inlining multiplies the syntax's depth (a function of 200 levels called 64 deep):
  // a limit here, and the IR's own on the expressions it builds, keep the recursion
  // off the end of the stack.
  if (++lower_depth_ > max_lower_depth) {
    lower_depth_ = 0;
    fail(ep->span, "this expression is too deep once its functions are inlined (over " +
                       std::to_string(max_lower_depth) + " levels)");
  }
  struct Leave {
    int& d;
    ~Leave() { --d; }
  } leave{lower_depth_};
  try {
    return lower_node(ep, env);
  } catch (const SyntaxError&) {
    throw;
  } catch (const ValueError& error) {
    fail(ep->span, engine_message(error) + " once its functions are inlined");
  }
}

Val ExprLowering::lower_node(const ast::ExprPtr& ep, const Env& env) {
  const Expr& e = *ep;
  switch (e.kind) {
    case K::integer:
    case K::real:
      return scalar_val(ir::constant(literal_number(e, *program_.source)));
    case K::boolean:
      return scalar_val(ir::constant(e.text == "true"));
    case K::symbol:
      return scalar_val(ir::symbol(e.text));
    case K::string:
      fail(e.span, "strings have no field type: a rule cannot compute one (use a symbol `name)");
    case K::undef:
      // In a rule, no cell: the empty reference a cell field holds before it is set.
      return scalar_val(ir::constant(CellRef{0, -1}));
    case K::name:
      return name(e, env);
    case K::self: {
      Val v;
      v.kind = Val::Kind::self;
      return v;
    }
    case K::record: {
      Val v;
      v.kind = Val::Kind::record;
      for (const auto& f : e.fields) v.fields.push_back({f.name, lower(f.value, env)});
      return v;
    }
    case K::tuple:
      fail(e.span, "a tuple is not a value a rule can compute (a replacement lists its values after '=>')");
    case K::unary: {
      const ir::Expr a = scalar(lower(e.args[0], env), e.args[0]);
      return scalar_val(e.text == "-" ? ir::unary(ir::Op::neg, a) : ir::negation(a));
    }
    case K::binary:
      return binary(e, env);
    case K::call:
      return call(e, env);
    case K::options:
      fail(e.span, "options [...] apply a transformation; inside a rule there is nothing to apply");
    case K::field:
      return field(lower(e.args[0], env), e);
    case K::at: {
      const Val collection = lower(e.args[0], env);
      if (collection.kind != Val::Kind::self)
        fail(e.args[0]->span, "x.(c) reads a cell of the collection: write self.(c)");
      Val c = lower(e.args[1], env);
      if (c.kind == Val::Kind::scalar) return cell_val(c.e);
      if (!is_cell(c))
        fail(e.args[1]->span, std::string("self.(...) needs a cell, found ") + kind_name(c.kind));
      return c;
    }
    case K::let: {
      Env inner = env;
      // `let a = .. and b = ..`: every binding sees the scope before the let.
      std::vector<std::pair<std::string, Val>> bound;
      for (const auto& b : e.bindings) bound.emplace_back(b.name, lower(b.value, env));
      for (auto& [n, v] : bound) inner.insert_or_assign(n, std::move(v));
      return lower(e.args[0], inner);
    }
    case K::if_: {
      const ir::Expr condition = scalar(lower(e.args[0], env), e.args[0]);
      return choose(condition, lower(e.args[1], env), lower(e.args[2], env), e);
    }
    case K::lambda: {
      auto c = std::make_shared<Closure>();
      c->params = e.params;
      c->body = e.args[0];
      c->env = std::make_shared<const Env>(env);
      Val v;
      v.kind = Val::Kind::closure;
      v.closure = std::move(c);
      return v;
    }
  }
  fail(e.span, "unsupported expression");
}

Val ExprLowering::name(const ast::Expr& e, const Env& env) {
  if (auto it = env.find(e.text); it != env.end()) return it->second;
  if (rule_.parameters.contains(e.text)) return scalar_val(ir::parameter(e.text));
  if (auto it = program_.constants.find(e.text); it != program_.constants.end())
    return scalar_val(ir::constant(it->second));
  if (auto it = program_.functions.find(e.text); it != program_.functions.end()) {
    auto c = std::make_shared<Closure>();
    c->name = e.text;
    c->params = it->second->params;
    c->body = it->second->body;
    c->env = std::make_shared<const Env>();
    Val v;
    v.kind = Val::Kind::closure;
    v.closure = std::move(c);
    return v;
  }
  if (unary_builtins.contains(e.text) || binary_builtins.contains(e.text) || fold_builtins.contains(e.text))
    fail(e.span, "the builtin '" + e.text + "' must be called here: " + e.text + "(...)");
  if (program_.runtime_names.contains(e.text))
    fail(e.span, "'" + e.text + "' is computed when the program runs; a rule can only read constants");
  fail(e.span, "unknown name '" + e.text + "'" + did_you_mean(e.text, visible_names(env)));
}

Val ExprLowering::field(const Val& v, const ast::Expr& e) {
  const std::string& f = e.text;
  const bool cell_typed = program_.cell_fields.contains(f);
  switch (v.kind) {
    case Val::Kind::element: {
      const std::string& type = rule_.element_types[static_cast<std::size_t>(v.element)];
      if (!type.empty()) {
        const RecordType& rt = *program_.records.at(type);
        std::vector<std::string> names;
        bool found = false;
        for (const auto& [n, _] : rt.fields) names.push_back(n), found = found || n == f;
        if (!found)
          fail(e.span, "unknown field '" + f + "' of " + type + did_you_mean(f, names) +
                           " (the pattern types '" +
                           rule_.element_names[static_cast<std::size_t>(v.element)] + "' as " + type + ")");
      }
      const ir::Expr x = ir::field(v.element, f);
      return cell_typed ? cell_val(x) : scalar_val(x);
    }
    case Val::Kind::cell: {
      const ir::Expr x = ir::cell_field(v.e, f);
      return cell_typed ? cell_val(x) : scalar_val(x);
    }
    case Val::Kind::item: {
      const ir::Expr x = ir::item_field(f);
      return cell_typed ? cell_val(x) : scalar_val(x);
    }
    case Val::Kind::record:
    case Val::Kind::fusion: {
      for (const auto& [n, x] : v.fields)
        if (n == f) return x;
      if (v.kind == Val::Kind::fusion) {
        Val base;
        base.kind = Val::Kind::element;
        base.element = v.element;
        return field(base, e);
      }
      std::vector<std::string> names;
      for (const auto& [n, _] : v.fields) names.push_back(n);
      fail(e.span, "this record has no field '" + f + "'" + did_you_mean(f, names));
    }
    default:
      fail(e.span,
           std::string("'.") + f + "' reads a field, but the value on its left is " + kind_name(v.kind));
  }
}

Val ExprLowering::binary(const ast::Expr& e, const Env& env) {
  const std::string& op = e.text;
  const Val a = lower(e.args[0], env);
  const Val b = lower(e.args[1], env);
  if (op == "+" && (b.kind == Val::Kind::record || b.kind == Val::Kind::fusion)) {
    // Asymmetric fusion r + r': the fields of r, those of r' added or overriding.
    Val out;
    if (a.kind == Val::Kind::element || a.kind == Val::Kind::fusion) {
      out = a;
      out.kind = Val::Kind::fusion;
    } else if (a.kind == Val::Kind::record) {
      out = a;
    } else {
      fail(e.args[0]->span, std::string("r + {...} fuses records; the left side is ") + kind_name(a.kind));
    }
    for (const auto& [n, x] : b.fields) {
      bool replaced = false;
      for (auto& [m, y] : out.fields)
        if (m == n) y = x, replaced = true;
      if (!replaced) out.fields.push_back({n, x});
    }
    return out;
  }
  static const std::map<std::string, ir::Op, std::less<>> compare_ops{{"==", ir::Op::eq}, {"!=", ir::Op::ne},
                                                                      {"<", ir::Op::lt},  {"<=", ir::Op::le},
                                                                      {">", ir::Op::gt},  {">=", ir::Op::ge}};
  if (compare_ops.contains(op)) return compare(e, a, b);
  static const std::map<std::string, ir::Op, std::less<>> arithmetic{
      {"+", ir::Op::add}, {"-", ir::Op::sub},          {"*", ir::Op::mul},
      {"/", ir::Op::div}, {"&&", ir::Op::logical_and}, {"||", ir::Op::logical_or}};
  const auto it = arithmetic.find(op);
  if (it == arithmetic.end())
    fail(e.span, op == "mod"
                     ? std::string("'mod' has no IR operation: use it in constants and at the toplevel")
                     : "'" + op +
                           "' works on sequences and collections; a rule's values are numbers, bools, "
                           "symbols and cells");
  return scalar_val(ir::binary(it->second, scalar(a, e.args[0]), scalar(b, e.args[1])));
}

Val ExprLowering::compare(const ast::Expr& e, const Val& a, const Val& b) {
  const ir::Op op = e.text == "=="   ? ir::Op::eq
                    : e.text == "!=" ? ir::Op::ne
                    : e.text == "<"  ? ir::Op::lt
                    : e.text == "<=" ? ir::Op::le
                    : e.text == ">"  ? ir::Op::gt
                                     : ir::Op::ge;
  // Two cells compare as cells (vi == ve.vi, ve.vi declared `cell`); a pattern
  // variable compared with anything else, or ordered (x > y: cells have no order),
  // stands for its value.
  const bool ordering = op != ir::Op::eq && op != ir::Op::ne;
  // x == <undef>, x.f != <undef>: whether the value (a field that is not a cell
  // reference) is absent; a cell field compares with the empty reference.
  if (!ordering && (is_undef(a) || is_undef(b))) {
    const Val& other = is_undef(a) ? b : a;
    if (const ir::Expr p = presence(other)) return scalar_val(op == ir::Op::eq ? ir::negation(p) : p);
  }
  const bool values = a.kind == Val::Kind::element && b.kind == Val::Kind::element;
  if (is_cell(a) && is_cell(b) && !(ordering && values)) {
    if (op != ir::Op::eq && op != ir::Op::ne) fail(e.span, "cells compare only with == and !=");
    return scalar_val(ir::binary(op, cell_of(a), cell_of(b)));
  }
  return scalar_val(ir::binary(op, scalar(a, e.args[0]), scalar(b, e.args[1])));
}

bool is_undef(const Val& v) {
  if (v.kind != Val::Kind::scalar || !v.e || v.e->kind != ir::ExprNode::Kind::constant) return false;
  const auto* c = std::get_if<CellRef>(&v.e->value);
  return c && c->id < 0;
}

ir::Expr ExprLowering::presence(const Val& v) const {
  if (v.kind == Val::Kind::element) return ir::present(v.element, rule_.value_field);
  if (v.kind == Val::Kind::scalar && v.e && v.e->kind == ir::ExprNode::Kind::field &&
      !program_.cell_fields.contains(v.e->name))
    return ir::present(v.e->element, v.e->name);
  return nullptr;
}

Val ExprLowering::choose(const rewrite::Expr& condition, const Val& yes, const Val& no, const ast::Expr& at) {
  if (yes.kind == Val::Kind::record && no.kind == Val::Kind::record) {
    if (yes.fields.size() != no.fields.size())
      fail(at.span, "the branches of this 'if' are records with different fields");
    Val out;
    out.kind = Val::Kind::record;
    for (std::size_t i = 0; i < yes.fields.size(); ++i) {
      const Val* other = nullptr;
      for (const auto& [n, x] : no.fields)
        if (n == yes.fields[i].name) other = &x;
      if (!other)
        fail(at.span, "the 'then' branch has field '" + yes.fields[i].name + "', the 'else' branch not");
      out.fields.push_back({yes.fields[i].name, choose(condition, yes.fields[i].value, *other, at)});
    }
    return out;
  }
  if (yes.kind == Val::Kind::record || no.kind == Val::Kind::record || yes.kind == Val::Kind::closure ||
      no.kind == Val::Kind::closure || yes.kind == Val::Kind::fusion || no.kind == Val::Kind::fusion)
    fail(at.span, std::string("the branches of this 'if' are ") + kind_name(yes.kind) + " and " +
                      kind_name(no.kind) +
                      ": a rule chooses between numbers, or between records with the same fields");
  // A cell on either side makes both cells (if first then v else acc.vi fi).
  if (is_cell(yes) || is_cell(no)) {
    const ir::Expr a = is_cell(yes) ? cell_of(yes) : yes.e, b = is_cell(no) ? cell_of(no) : no.e;
    return cell_val(ir::select(condition, a, b));
  }
  auto as_scalar = [&](const Val& v, const ast::ExprPtr& where) { return scalar(v, where); };
  return scalar_val(ir::select(condition, as_scalar(yes, at.args[1]), as_scalar(no, at.args[2])));
}

ast::ExprPtr take_type_tests(const ast::ExprPtr& guard, const ProgramScope& program,
                             std::vector<TypeTest>& tests) {
  if (guard->kind == K::binary && guard->text == "&&") {
    ast::ExprPtr a = take_type_tests(guard->args[0], program, tests);
    ast::ExprPtr b = take_type_tests(guard->args[1], program, tests);
    if (!a || !b) return a ? a : b;
    if (a == guard->args[0] && b == guard->args[1]) return guard;
    auto both = std::make_shared<ast::Expr>(*guard);
    both->args = {a, b};
    return both;
  }
  if (guard->kind == K::call && guard->args.size() == 2 && guard->args[0]->kind == K::name &&
      program.records.contains(guard->args[0]->text) && !program.functions.contains(guard->args[0]->text) &&
      guard->args[1]->kind == K::name) {
    tests.push_back({guard->args[1]->text, guard->args[0]->text, guard->span});
    return nullptr;
  }
  return guard;
}

Val ExprLowering::call(const ast::Expr& e, const Env& env) {
  const ast::ExprPtr& callee = e.args[0];
  if (callee->kind == K::name && program_.records.contains(callee->text) && !env.contains(callee->text) &&
      !program_.functions.contains(callee->text))
    fail(e.span, "the record test " + callee->text +
                     "(x) is supported as a guard, alone or joined by &&, on a pattern element or a clause "
                     "(x / " +
                     callee->text + "(x), the same as x:" + callee->text +
                     "): the engine tests record types when it matches, not inside expressions");
  std::vector<Val> args;
  for (std::size_t i = 1; i < e.args.size(); ++i) args.push_back(lower(e.args[i], env));
  if (callee->kind == K::name && !env.contains(callee->text) && !program_.functions.contains(callee->text)) {
    const std::string& n = callee->text;
    if (unary_builtins.contains(n) || binary_builtins.contains(n) || fold_builtins.contains(n))
      return builtin(n, args, e);
  }
  return apply(lower(callee, env), std::move(args), e);
}

Val ExprLowering::apply(const Val& f, std::vector<Val> args, const ast::Expr& at) {
  if (f.kind != Val::Kind::closure)
    fail(at.args[0]->span,
         std::string("this is ") + kind_name(f.kind) + ", not a function: it cannot be called");
  const Closure& c = *f.closure;
  std::vector<Val> all = c.bound;
  all.insert(all.end(), args.begin(), args.end());
  if (all.size() < c.params.size()) {  // a partial application: curried
    auto partial = std::make_shared<Closure>(c);
    partial->bound = std::move(all);
    Val v;
    v.kind = Val::Kind::closure;
    v.closure = std::move(partial);
    return v;
  }
  if (++inline_depth_ > max_inline_depth)
    fail(at.span,
         "the call of '" + (c.name.empty() ? std::string("a lambda") : c.name) +
             "' recurses more than 64 levels deep: a rule's functions are inlined, so they cannot recurse "
             "without a bound known when the program is compiled");
  Env inner = *c.env;
  for (std::size_t i = 0; i < c.params.size(); ++i) inner.insert_or_assign(c.params[i], all[i]);
  Val result = lower(c.body, inner);
  --inline_depth_;
  if (all.size() > c.params.size()) {
    std::vector<Val> rest(all.begin() + static_cast<std::ptrdiff_t>(c.params.size()), all.end());
    return apply(result, std::move(rest), at);
  }
  return result;
}

Val ExprLowering::builtin(const std::string& n, const std::vector<Val>& args, const ast::Expr& at) {
  auto arity = [&](std::size_t k) {
    if (args.size() != k)
      fail(at.span, "'" + n + "' takes " + std::to_string(k) + " argument" + (k == 1 ? "" : "s") +
                        ", given " + std::to_string(args.size()));
  };
  if (auto it = unary_builtins.find(n); it != unary_builtins.end()) {
    arity(1);
    return scalar_val(ir::unary(it->second, scalar(args[0], at.args[1])));
  }
  if (auto it = binary_builtins.find(n); it != binary_builtins.end()) {
    arity(2);
    return scalar_val(ir::binary(it->second, scalar(args[0], at.args[1]), scalar(args[1], at.args[2])));
  }
  arity(3);
  return fold(fold_builtins.at(n), args, at);
}

Val ExprLowering::fold(rewrite::FoldOver over, const std::vector<Val>& args, const ast::Expr& at) {
  const Val& f = args[0];
  const Val& initial = args[1];
  const Val& of = args[2];
  if (f.kind != Val::Kind::closure)
    fail(at.args[1]->span, "a fold's first argument is a function (fun x acc -> ...)");
  if (of.kind != Val::Kind::element)
    fail(at.args[3]->span,
         "a fold visits the cells around a pattern variable; this is " + std::string(kind_name(of.kind)));
  const bool record = initial.kind == Val::Kind::record;
  std::vector<std::string> names;
  std::vector<ir::Expr> start;
  Val accumulator;
  if (record) {
    accumulator.kind = Val::Kind::record;
    for (const auto& [n, x] : initial.fields) {
      names.push_back(n);
      start.push_back(scalar(x, at.args[2]));
      accumulator.fields.push_back({n, scalar_val(ir::accumulator(n))});
    }
  } else {
    // Named after the function's accumulator parameter (fun y s -> ...), as a
    // hand-built fold would name it.
    const Closure& c = *f.closure;
    const std::size_t acc = c.bound.size() + 1;  // (item, acc) follow the bound arguments
    names.push_back(acc < c.params.size() ? c.params[acc] : "acc");
    start.push_back(scalar(initial, at.args[2]));
    accumulator = scalar_val(ir::accumulator(names.back()));
  }
  Val item;
  item.kind = Val::Kind::item;
  // MGS passes the visited cell first, then the accumulator (fun e acc -> ...).
  const Val next = apply(f, {item, accumulator}, at);
  std::vector<ir::Expr> step;
  if (record) {
    if (next.kind != Val::Kind::record)
      fail(at.args[1]->span,
           "the fold starts from a record, so its function must return a record with the same fields");
    for (const std::string& n : names) {
      const Val* x = nullptr;
      for (const auto& [m, y] : next.fields)
        if (m == n) x = &y;
      if (!x)
        fail(at.args[1]->span, "the fold's function does not return the field '" + n + "' of its start");
      step.push_back(stored(*x, at.args[1]));
    }
  } else {
    step.push_back(stored(next, at.args[1]));
  }
  const ir::Expr folded = over == ir::FoldOver::incident
                              ? ir::incident_fold(of.element, 0, names, start, step)
                              : ir::fold(over, of.element, names, start, step);
  if (!record) return scalar_val(ir::fold_result(folded, names.front()));
  Val out;
  out.kind = Val::Kind::record;
  for (const std::string& n : names) out.fields.push_back({n, scalar_val(ir::fold_result(folded, n))});
  return out;
}

// -- Constants ----------------------------------------------------------------------

namespace {

double as_double(const Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return std::nan("");
}

class ConstantEvaluator {
 public:
  explicit ConstantEvaluator(const ProgramScope& program) : program_(program) {}

  Value eval(const ast::ExprPtr& ep) {
    const Expr& e = *ep;
    switch (e.kind) {
      case K::integer:
      case K::real:
        return literal_number(e, *program_.source);
      case K::boolean:
        return e.text == "true";
      case K::name: {
        const auto it = program_.constants.find(e.text);
        if (it == program_.constants.end()) fail(e.span, "'" + e.text + "' is not a constant");
        return it->second;
      }
      case K::unary: {
        const Value a = eval(e.args[0]);
        if (e.text == "!") return !std::get<bool>(require_bool(a, e));
        if (const auto* i = std::get_if<std::int64_t>(&a)) {
          if (*i == std::numeric_limits<std::int64_t>::min())
            fail(e.span, "integer overflow in a constant expression");
          return -*i;
        }
        return -number(a, e);
      }
      case K::binary:
        return binary(e);
      case K::call:
        return call(e);
      default:
        fail(e.span, "not a constant expression");
    }
  }

 private:
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(*program_.source, span, message);
  }
  double number(const Value& v, const Expr& at) const {
    if (std::holds_alternative<bool>(v)) fail(at.span, "expected a number, found a bool");
    return as_double(v);
  }
  Value require_bool(const Value& v, const Expr& at) const {
    if (!std::holds_alternative<bool>(v)) fail(at.span, "expected a bool");
    return v;
  }

  Value binary(const Expr& e) {
    const Value a = eval(e.args[0]), b = eval(e.args[1]);
    const std::string& op = e.text;
    if (op == "&&" || op == "||") {
      const bool x = std::get<bool>(require_bool(a, *e.args[0])),
                 y = std::get<bool>(require_bool(b, *e.args[1]));
      return op == "&&" ? (x && y) : (x || y);
    }
    const auto* ia = std::get_if<std::int64_t>(&a);
    const auto* ib = std::get_if<std::int64_t>(&b);
    if (op == "/" || op == "mod") {
      if ((ib && *ib == 0) || (!ib && number(b, *e.args[1]) == 0.0))
        fail(e.args[1]->span, "division by zero in a constant expression");
    }
    if (ia && ib) {
      if (const auto v = integer_arithmetic(op, *ia, *ib)) return *v;
      if (op == "+" || op == "-" || op == "*" || op == "/" || op == "mod")
        fail(e.span, "integer overflow in a constant expression");
    }
    const double x = number(a, *e.args[0]), y = number(b, *e.args[1]);  // the left operand's error first
    if (const auto v = float_arithmetic(op, x, y)) return *v;
    fail(e.span, "'" + op + "' is not a constant operation");
  }

  Value call(const Expr& e) {
    if (e.args[0]->kind != K::name || e.args.size() != 2) fail(e.span, "not a constant expression");
    const std::string& f = e.args[0]->text;
    const double x = number(eval(e.args[1]), *e.args[1]);
    if (f == "sqrt") {
      if (x < 0) fail(e.args[1]->span, "sqrt of a negative constant");
      return std::sqrt(x);
    }
    if (f == "exp") return std::exp(x);
    if (f == "log") {
      if (x <= 0) fail(e.args[1]->span, "log of a constant <= 0");
      return std::log(x);
    }
    if (f == "cos") return std::cos(x);
    if (f == "sin") return std::sin(x);
    if (f == "abs") return std::abs(x);
    if (f == "float") return x;
    fail(e.span, "not a constant expression");
  }

  const ProgramScope& program_;
};

}  // namespace

Value constant_value(const ast::ExprPtr& e, const ProgramScope& program) {
  return ConstantEvaluator(program).eval(e);
}

bool is_constant(const ast::ExprPtr& e, const ProgramScope& program) {
  switch (e->kind) {
    case K::integer:
    case K::real:
    case K::boolean:
      return true;
    case K::name:
      return program.constants.contains(e->text);
    case K::unary:
      return is_constant(e->args[0], program);
    case K::binary:
      return is_constant(e->args[0], program) && is_constant(e->args[1], program);
    case K::call:
      return e->args.size() == 2 && e->args[0]->kind == K::name &&
             !program.functions.contains(e->args[0]->text) && unary_builtins.contains(e->args[0]->text) &&
             is_constant(e->args[1], program);
    default:
      return false;
  }
}

}  // namespace topocoll::lang::detail

namespace topocoll::lang::detail {

Value literal_number(const ast::Expr& e, const Source& source) {
  if (e.kind == K::integer) {
    try {
      return std::int64_t{std::stoll(e.text)};
    } catch (const std::exception&) {
      throw SyntaxError(source, e.span, "the integer " + e.text + " does not fit in 64 bits");
    }
  }
  try {
    const double x = std::stod(e.text);
    if (std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  throw SyntaxError(source, e.span, "the number " + e.text + " is out of the range of a float (64 bits)");
}

std::optional<Value> float_arithmetic(std::string_view op, double a, double b) {
  if (op == "+") return a + b;
  if (op == "-") return a - b;
  if (op == "*") return a * b;
  if (op == "/") return a / b;
  if (op == "mod") return std::fmod(a, b);
  if (op == "==") return a == b;
  if (op == "!=") return a != b;
  if (op == "<") return a < b;
  if (op == "<=") return a <= b;
  if (op == ">") return a > b;
  if (op == ">=") return a >= b;
  return std::nullopt;
}

std::string engine_message(const std::exception& e) {
  std::string m = e.what();
  if (!m.empty() && m[0] == '[')
    if (const auto close = m.find("] "); close != std::string::npos) m = m.substr(close + 2);
  if (const auto open = m.rfind(" [src/"); open != std::string::npos && m.back() == ']') m.erase(open);
  return m;
}

std::optional<std::int64_t> integer_arithmetic(std::string_view op, std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (op == "+") return __builtin_add_overflow(a, b, &r) ? std::nullopt : std::optional(r);
  if (op == "-") return __builtin_sub_overflow(a, b, &r) ? std::nullopt : std::optional(r);
  if (op == "*") return __builtin_mul_overflow(a, b, &r) ? std::nullopt : std::optional(r);
  if (op == "/" || op == "mod") {
    // The one quotient that does not fit: INT64_MIN / -1 (a trap, not a wrap, on x86).
    if (b == 0 || (a == std::numeric_limits<std::int64_t>::min() && b == -1)) return std::nullopt;
    return op == "/" ? a / b : a % b;
  }
  return std::nullopt;
}

}  // namespace topocoll::lang::detail
