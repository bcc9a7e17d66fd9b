#include "topocoll/lang/run.hpp"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <variant>

#include "lang/ast.hpp"
#include "lang/gbf.hpp"
#include "lang/lower.hpp"
#include "lang/stack_guard.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/complex/incidence.hpp"
#include "topocoll/complex/topology.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/io/mesh_text.hpp"
#include "topocoll/io/state.hpp"
#include "topocoll/io/time_series.hpp"
#include "topocoll/rewrite/apply.hpp"

namespace topocoll::lang {

namespace {

using ast::Expr;
using ast::ExprPtr;
using K = ast::Expr::Kind;

struct SymbolName {
  std::string name;
};
struct Closure;
struct Applicable;
/// A time series being written (series("run.h5")): frames, then close.
struct Series {
  std::unique_ptr<TimeSeriesWriter> writer;
};
using RValue = std::variant<std::monostate, double, std::int64_t, bool, std::string, SymbolName,
                            std::shared_ptr<Complex>, std::shared_ptr<const Closure>,
                            std::shared_ptr<const Applicable>, std::shared_ptr<Series>>;
using Env = std::map<std::string, RValue, std::less<>>;

struct Closure {
  std::string name;
  std::vector<std::string> params;
  ExprPtr body;
  std::shared_ptr<const Env> env;  ///< null: the globals (a top-level fun)
  std::vector<RValue> bound;
};

/// A transformation, patch or builtin with the options a call site gave it.
struct Applicable {
  enum class Kind : std::uint8_t { transformation, patch, builtin, gbf } kind = Kind::builtin;
  std::string name;
  std::map<std::string, RValue, std::less<>> options;
  bool fixpoint = false;  ///< [*]
};

// Every builtin the toplevel knows by name (for lookups and suggestions).
const std::vector<std::string> builtin_names{
    "series", "frame",     "close",       "mechanics",    "count", "betti", "sheet", "grid",
    "ring",   "line",      "icosahedron", "cube_surface", "tube",  "load",  "save",  "print",
    "size",   "set_value", "sqrt",        "abs",          "exp",   "log",   "cos",   "sin",
    "float",  "int",       "min",         "max",          "seq",   "iota"};

constexpr int max_call_depth = 10000;
constexpr std::int64_t fixpoint_cap = 1'000'000;

}  // namespace

struct Runner::State {
  const Program* program_;
  mutable std::mutex caller_mutex;
  RunOptions options;
  Env globals;
  std::vector<std::string> collection_order;
  // Plans compiled per (name, complex): a collection keeps its fields, so a plan
  // made on its first application serves every later one.
  std::map<std::pair<std::string, const Complex*>, std::unique_ptr<rewrite::CompiledTransformation>>
      transformations;
  std::map<std::pair<std::string, const Complex*>, std::unique_ptr<rewrite::CompiledPatch>> patches;
  // The mechanics of a collection lives across calls (its velocities, its clock, the
  // ramp), with the options it was made with.
  struct MechanicsState {
    std::unique_ptr<Mechanics> mechanics;
    std::string made_with;
  };
  std::map<const Complex*, MechanicsState> mechanics;
  std::vector<std::shared_ptr<Series>> open_series;  ///< closed when the run ends
  /// The collections that are seqs (built by seq:(), e1, ..., s and iota).
  std::map<const Complex*, std::weak_ptr<Complex>> seqs;
  int depth = 0;
  std::unique_ptr<detail::StackGuard> stack;  ///< made where a run starts

  const Program& program() const { return *program_; }

  State(const Program& p, RunOptions o) : program_(&p), options(std::move(o)) {
    if (!options.print) options.print = [](std::string_view s) { std::cout << s << std::flush; };
  }

  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(program().source(), span, message);
  }

  // -- Values ---------------------------------------------------------------------
  static std::string type_name(const RValue& v) {
    switch (v.index()) {
      case 0:
        return "nothing";
      case 1:
        return "a float";
      case 2:
        return "an int";
      case 3:
        return "a bool";
      case 4:
        return "a string";
      case 5:
        return "a symbol";
      case 6:
        return "a collection";
      case 7:
        return "a function";
      case 9:
        return "a time series";
      default: {
        const auto& a = *std::get<std::shared_ptr<const Applicable>>(v);
        return a.kind == Applicable::Kind::builtin ? "the builtin " + a.name
               : a.kind == Applicable::Kind::patch ? "the patch " + a.name
                                                   : "the transformation " + a.name;
      }
    }
  }

  std::string show(const RValue& v) const {
    std::ostringstream out;
    out.precision(17);
    if (const auto* d = std::get_if<double>(&v)) {
      out << *d;
    } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
      out << *i;
    } else if (const auto* b = std::get_if<bool>(&v)) {
      out << (*b ? "true" : "false");
    } else if (const auto* s = std::get_if<std::string>(&v)) {
      out << *s;
    } else if (const auto* y = std::get_if<SymbolName>(&v)) {
      out << '`' << y->name;
    } else if (const auto* c = std::get_if<std::shared_ptr<Complex>>(&v); c && is_seq(*c)) {
      for (const RValue& x : seq_items(**c)) out << show(x) << ", ";
      out << "seq:()";
    } else if (const auto* c = std::get_if<std::shared_ptr<Complex>>(&v)) {
      const Complex& x = **c;
      out << "<collection: " << x.dimension() << "-complex, cells";
      for (int d = 0; d <= x.dimension(); ++d) out << ' ' << x.count(d);
      out << ">";
    } else if (std::holds_alternative<std::shared_ptr<const Closure>>(v)) {
      out << "<fun>";
    } else if (const auto* a = std::get_if<std::shared_ptr<const Applicable>>(&v)) {
      out << "<"
          << ((*a)->kind == Applicable::Kind::patch     ? "patch "
              : (*a)->kind == Applicable::Kind::builtin ? "builtin "
                                                        : "trans ")
          << (*a)->name << ">";
    } else {
      out << "()";
    }
    return out.str();
  }

  double number(const RValue& v, const Expr& at) const {
    if (const auto* d = std::get_if<double>(&v)) return *d;
    if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
    fail(at.span, "expected a number, found " + type_name(v));
  }
  std::int64_t integer(const RValue& v, const Expr& at) const {
    if (const auto* i = std::get_if<std::int64_t>(&v)) return *i;
    if (const auto* d = std::get_if<double>(&v); d && std::floor(*d) == *d && std::abs(*d) < 9e15)
      return static_cast<std::int64_t>(*d);
    fail(at.span, "expected an integer, found " + type_name(v));
  }
  bool boolean(const RValue& v, const Expr& at) const {
    if (const auto* b = std::get_if<bool>(&v)) return *b;
    fail(at.span, "expected a bool, found " + type_name(v));
  }
  std::shared_ptr<Complex> collection(const RValue& v, const Expr& at) const {
    if (const auto* c = std::get_if<std::shared_ptr<Complex>>(&v)) return *c;
    fail(at.span, "expected a collection, found " + type_name(v));
  }

  // -- Phrases --------------------------------------------------------------------
  void run() {
    for (const ast::Decl& d : program().syntax().decls) {
      // Constant globals are declarations too: the rules already folded them.
      const bool computes = d.kind == ast::Decl::Kind::expr ||
                            (d.kind == ast::Decl::Kind::global && !program().globals().contains(d.name));
      if (!(options.declarations_only && computes)) phrase(d);
    }
  }

  void phrase(const ast::Decl& d) {
    switch (d.kind) {
      case ast::Decl::Kind::global: {
        RValue v = eval(d.body, globals);
        if (std::holds_alternative<std::shared_ptr<Complex>>(v)) collection_order.push_back(d.name);
        globals.insert_or_assign(d.name, std::move(v));
        return;
      }
      case ast::Decl::Kind::fun: {
        auto c = std::make_shared<Closure>();
        c->name = d.name;
        c->params = d.params;
        c->body = d.body;
        globals.insert_or_assign(d.name, std::shared_ptr<const Closure>(c));
        return;
      }
      case ast::Decl::Kind::trans:
      case ast::Decl::Kind::patch: {
        auto a = std::make_shared<Applicable>();
        a->kind =
            d.kind == ast::Decl::Kind::trans ? Applicable::Kind::transformation : Applicable::Kind::patch;
        a->name = d.name;
        globals.insert_or_assign(d.name, std::shared_ptr<const Applicable>(a));
        return;
      }
      case ast::Decl::Kind::expr: {
        const RValue v = eval(d.body, globals);
        if (options.echo_results) options.print(show(v) + "\n");
        return;
      }
      case ast::Decl::Kind::gbf: {
        auto a = std::make_shared<Applicable>();
        a->kind = Applicable::Kind::gbf;
        a->name = d.name;
        globals.insert_or_assign(d.name, std::shared_ptr<const Applicable>(a));
        return;
      }
      case ast::Decl::Kind::record:
      case ast::Decl::Kind::state:
        return;
    }
  }

  // -- Expressions ----------------------------------------------------------------
  RValue lookup(const Expr& e, const Env& env) const {
    if (auto it = env.find(e.text); it != env.end()) return it->second;
    if (auto it = globals.find(e.text); it != globals.end()) return it->second;
    for (const auto& b : builtin_names)
      if (b == e.text) {
        auto a = std::make_shared<Applicable>();
        a->name = b;
        return std::shared_ptr<const Applicable>(a);
      }
    std::vector<std::string> names = builtin_names;
    for (const auto& [n, _] : env) names.push_back(n);
    for (const auto& [n, _] : globals) names.push_back(n);
    fail(e.span, "unknown name '" + e.text + "'" + did_you_mean(e.text, names));
  }

  /// Evaluates e; calls in tail position loop here instead of recursing, so that
  /// drivers such as run(step(c), n - 1) run in constant stack.
  RValue eval(const ExprPtr& start, const Env& start_env) {
    if (++depth > max_call_depth || (stack && stack->exhausted())) {
      --depth;
      fail(start->span, "the program recurses too deeply outside tail position (" + std::to_string(depth) +
                            " calls; a call in tail position, as in run(step(c), n - 1), takes no stack)");
    }
    struct Leave {
      int& d;
      ~Leave() { --d; }
    } leave{depth};
    ExprPtr e = start;
    std::shared_ptr<Env> owned;  // the environment of a tail call
    const Env* env = &start_env;
    for (;;) {
      switch (e->kind) {
        case K::if_:
          e = boolean(eval(e->args[0], *env), *e->args[0]) ? e->args[1] : e->args[2];
          continue;
        case K::let: {
          auto inner = std::make_shared<Env>(*env);
          for (const auto& b : e->bindings) inner->insert_or_assign(b.name, eval(b.value, *env));
          owned = inner;
          env = owned.get();
          e = e->args[0];
          continue;
        }
        case K::call: {
          const RValue f = eval(e->args[0], *env);
          std::vector<RValue> args;
          for (std::size_t i = 1; i < e->args.size(); ++i) args.push_back(eval(e->args[i], *env));
          const auto* closure = std::get_if<std::shared_ptr<const Closure>>(&f);
          if (closure && (*closure)->bound.size() + args.size() == (*closure)->params.size()) {
            const Closure& c = **closure;
            auto inner = std::make_shared<Env>(c.env ? *c.env : Env{});
            std::vector<RValue> all = c.bound;
            all.insert(all.end(), args.begin(), args.end());
            for (std::size_t i = 0; i < c.params.size(); ++i) inner->insert_or_assign(c.params[i], all[i]);
            owned = inner;
            env = owned.get();
            e = c.body;
            continue;
          }
          return apply(f, std::move(args), *e);
        }
        default:
          return eval_simple(*e, *env);
      }
    }
  }

  RValue eval_simple(const Expr& e, const Env& env) {
    switch (e.kind) {
      case K::integer:
      case K::real: {
        const Value v = detail::literal_number(e, program().source());
        if (const auto* i = std::get_if<std::int64_t>(&v)) return *i;
        return std::get<double>(v);
      }
      case K::boolean:
        return e.text == "true";
      case K::string:
        return e.text;
      case K::symbol:
        return SymbolName{e.text};
      case K::name:
        return lookup(e, env);
      case K::unary: {
        const RValue a = eval(e.args[0], env);
        if (e.text == "!") return !boolean(a, *e.args[0]);
        if (const auto* i = std::get_if<std::int64_t>(&a)) {
          if (*i == std::numeric_limits<std::int64_t>::min()) fail(e.span, "integer overflow");
          return -*i;
        }
        return -number(a, *e.args[0]);
      }
      case K::binary:
        return binary(e, env);
      case K::options:
        return with_options(e, env);
      case K::lambda: {
        auto c = std::make_shared<Closure>();
        c->params = e.params;
        c->body = e.args[0];
        c->env = std::make_shared<const Env>(env);
        return std::shared_ptr<const Closure>(c);
      }
      case K::tuple:
        return cons(e, env);
      case K::undef:
        return std::monostate{};  // the empty value: count(c, d, "f", <undef>) counts the cells without one
      case K::record:
      case K::field:
      case K::at:
      case K::self:
        fail(e.span,
             "this expression belongs in a rule; at the toplevel a program builds collections and "
             "applies transformations to them");
      default:
        fail(e.span, "unsupported expression");
    }
  }

  // -- Sequences ------------------------------------------------------------------
  // A seq is a line of vertices whose ids run in the sequence's order, each holding
  // an element in the vertex field `value`; rules on it match paths left to right.

  bool is_seq(const std::shared_ptr<Complex>& c) const {
    const auto it = seqs.find(c.get());
    return it != seqs.end() && it->second.lock() == c;
  }

  /// The elements of a seq, in order.
  std::vector<RValue> seq_items(const Complex& c) const {
    std::vector<RValue> out;
    if (c.count(0) == 0 || !c.fields(0).contains("value")) return out;
    for (CellId v = 0; v < c.count(0); ++v) {
      const Value x = c.values().get(0, v, "value");
      if (const auto* d = std::get_if<double>(&x))
        out.emplace_back(*d);
      else if (const auto* i = std::get_if<std::int64_t>(&x))
        out.emplace_back(*i);
      else if (const auto* b = std::get_if<bool>(&x))
        out.emplace_back(*b);
      else if (const auto* y = std::get_if<Symbol>(&x))
        out.emplace_back(SymbolName{c.values().symbols().name(*y)});
    }
    return out;
  }

  /// A new seq of these elements: numbers (float64 if any is a float), bools or symbols.
  RValue make_seq(const std::vector<RValue>& items, const std::vector<const Expr*>& at, Span where) {
    auto c =
        std::make_shared<Complex>(items.empty() ? empty_line() : line(static_cast<CellId>(items.size())));
    if (!items.empty()) {
      enum class Kind { number, boolean, symbol };
      auto kind_of = [&](std::size_t k) {
        const RValue& x = items[k];
        if (std::holds_alternative<double>(x) || std::holds_alternative<std::int64_t>(x)) return Kind::number;
        if (std::holds_alternative<bool>(x)) return Kind::boolean;
        if (std::holds_alternative<SymbolName>(x)) return Kind::symbol;
        fail(at[k] ? at[k]->span : where, "a seq holds numbers, bools or symbols, not " + type_name(x));
      };
      const Kind kind = kind_of(0);
      bool floats = false;
      for (std::size_t k = 0; k < items.size(); ++k) {
        if (kind_of(k) != kind)
          fail(at[k] ? at[k]->span : where, "the elements of a seq are of one kind: this is " +
                                                type_name(items[k]) + ", the first is " +
                                                type_name(items.front()));
        floats = floats || std::holds_alternative<double>(items[k]);
      }
      const FieldType type = kind == Kind::boolean  ? FieldType::boolean()
                             : kind == Kind::symbol ? FieldType::symbol()
                             : floats               ? FieldType::float64()
                                                    : FieldType::int64();
      c->fields(0).add("value", type);
      for (std::size_t k = 0; k < items.size(); ++k) {
        const RValue& x = items[k];
        const auto v = static_cast<CellId>(k);
        if (type == FieldType::float64())
          c->values().set(0, v, "value", number(x, at[k] ? *at[k] : *at.back()));
        else if (const auto* i = std::get_if<std::int64_t>(&x))
          c->values().set(0, v, "value", *i);
        else if (const auto* b = std::get_if<bool>(&x))
          c->values().set(0, v, "value", *b);
        else
          c->values().set(0, v, "value", c->values().symbols().intern(std::get<SymbolName>(x).name));
      }
    }
    seqs[c.get()] = c;
    return c;
  }

  static Complex empty_line() {
    IncidenceData in;
    in.dimension = 1;
    return Complex::from_incidence(in, {}, 1);
  }

  /// e1, e2, ..., s: the elements put before the seq s (a new seq).
  RValue cons(const Expr& e, const Env& env) {
    std::vector<RValue> items;
    std::vector<const Expr*> at;
    for (std::size_t k = 0; k + 1 < e.args.size(); ++k) {
      items.push_back(eval(e.args[k], env));
      at.push_back(e.args[k].get());
    }
    const RValue last = eval(e.args.back(), env);
    const auto* tail = std::get_if<std::shared_ptr<Complex>>(&last);
    if (!tail || !is_seq(*tail))
      fail(e.args.back()->span, "a sequence e1, e2, ..., s ends with a seq (1, 2, seq:()); this is " +
                                    (tail ? std::string("a collection that is not a seq") : type_name(last)));
    for (RValue& x : seq_items(**tail)) {
      items.push_back(std::move(x));
      at.push_back(nullptr);
    }
    return make_seq(items, at, e.args.back()->span);
  }

  /// On a seq, a <0,1> rule's consecutive elements are consecutive in the sequence:
  /// each one's vertex id is below the next one's. An element's value is its
  /// element, so `y, x` copies the value field only (the vertices keep their place).
  rewrite::Transformation ordered_on_seq(rewrite::Transformation t, const Expr& at) const {
    if (t.n != 0 || t.p != 1) return t;
    for (auto& r : t.rules)
      for (std::size_t k = 0; k + 1 < r.pattern.size(); ++k) {
        for (const auto* el : {&r.pattern[k], &r.pattern[k + 1]})
          if (el->min_repeat != 1 || el->max_repeat != 1)
            fail(at.span,
                 "applying " + t.name + " to a seq: repeated elements (x+, x*) are not supported on seqs");
        const rewrite::Expr before =
            rewrite::lt(rewrite::cell(static_cast<int>(k)), rewrite::cell(static_cast<int>(k + 1)));
        r.guard = r.guard ? rewrite::all_of(r.guard, before) : before;
      }
    for (auto& r : t.rules)
      for (auto& rep : r.replacement)
        if (rep.kind == rewrite::Replacement::Kind::copy)
          rep = rewrite::Replacement::value(rewrite::field(rep.source, t.value_field));
    return t;
  }

  RValue binary(const Expr& e, const Env& env) {
    const std::string& op = e.text;
    if (op == "&&")
      return boolean(eval(e.args[0], env), *e.args[0]) && boolean(eval(e.args[1], env), *e.args[1]);
    if (op == "||")
      return boolean(eval(e.args[0], env), *e.args[0]) || boolean(eval(e.args[1], env), *e.args[1]);
    const RValue a = eval(e.args[0], env), b = eval(e.args[1], env);
    if (const auto* sa = std::get_if<std::string>(&a); sa && op == "+")
      if (const auto* sb = std::get_if<std::string>(&b)) return *sa + *sb;
    if (op == "==" || op == "!=") {
      bool same;
      if (std::holds_alternative<SymbolName>(a) && std::holds_alternative<SymbolName>(b))
        same = std::get<SymbolName>(a).name == std::get<SymbolName>(b).name;
      else if (std::holds_alternative<bool>(a) && std::holds_alternative<bool>(b))
        same = std::get<bool>(a) == std::get<bool>(b);
      else
        same = number(a, *e.args[0]) == number(b, *e.args[1]);
      return op == "==" ? same : !same;
    }
    const auto* ia = std::get_if<std::int64_t>(&a);
    const auto* ib = std::get_if<std::int64_t>(&b);
    if ((op == "/" || op == "mod") && ((ib && *ib == 0) || (!ib && number(b, *e.args[1]) == 0.0)))
      fail(e.args[1]->span, "division by zero");
    if (ia && ib) {
      if (const auto v = detail::integer_arithmetic(op, *ia, *ib)) return *v;
      if (op == "+" || op == "-" || op == "*" || op == "/" || op == "mod") fail(e.span, "integer overflow");
    }
    const double x = number(a, *e.args[0]), y = number(b, *e.args[1]);  // the left operand's error first
    if (const auto v = detail::float_arithmetic(op, x, y)) {
      if (const auto* d = std::get_if<double>(&*v)) return *d;
      return std::get<bool>(*v);
    }
    fail(e.span, "'" + op + "' does not apply to " + type_name(a) + " and " + type_name(b));
  }

  RValue with_options(const Expr& e, const Env& env) {
    const RValue target = eval(e.args[0], env);
    const auto* a = std::get_if<std::shared_ptr<const Applicable>>(&target);
    if (!a || ((*a)->kind == Applicable::Kind::builtin && (*a)->name != "mechanics"))
      fail(e.args[0]->span,
           "options [...] apply to a transformation, a patch or mechanics, not to " + type_name(target));
    auto copy = std::make_shared<Applicable>(**a);
    if (e.star) copy->fixpoint = true;
    for (const auto& f : e.fields) {
      if (!f.value) {
        if (f.name == "fixpoint") {
          copy->fixpoint = true;
          continue;
        }
        fail(f.span, "option '" + f.name + "' needs a value (" + f.name + " = ...)");
      }
      RValue v = eval(f.value, env);
      if (f.name == "iter" && std::holds_alternative<std::string>(v))
        fail(f.value->span, "iter = N takes a number");
      if (f.name == "iter" && std::holds_alternative<std::monostate>(v)) copy->fixpoint = true;
      copy->options.insert_or_assign(f.name, std::move(v));
    }
    return std::shared_ptr<const Applicable>(copy);
  }

  RValue apply(const RValue& f, std::vector<RValue> args, const Expr& at) {
    if (const auto* c = std::get_if<std::shared_ptr<const Closure>>(&f)) {
      auto partial = std::make_shared<Closure>(**c);
      partial->bound.insert(partial->bound.end(), args.begin(), args.end());
      if (partial->bound.size() < partial->params.size()) return std::shared_ptr<const Closure>(partial);
      // More arguments than parameters: apply the result to the rest (currying).
      std::vector<RValue> rest(partial->bound.begin() + static_cast<std::ptrdiff_t>(partial->params.size()),
                               partial->bound.end());
      partial->bound.resize(partial->params.size());
      Env inner = partial->env ? *partial->env : Env{};
      for (std::size_t i = 0; i < partial->params.size(); ++i)
        inner.insert_or_assign(partial->params[i], partial->bound[i]);
      return apply(eval(partial->body, inner), std::move(rest), at);
    }
    const auto* a = std::get_if<std::shared_ptr<const Applicable>>(&f);
    if (!a) fail(at.args[0]->span, "this is " + type_name(f) + ", not a function: it cannot be called");
    if ((*a)->kind == Applicable::Kind::builtin && (*a)->name == "mechanics") {
      if (args.size() != 1) fail(at.span, "mechanics applies to one collection: mechanics[...](c)");
      return run_mechanics(**a, collection(args[0], *at.args[1]), at);
    }
    if ((*a)->kind == Applicable::Kind::builtin) return builtin(**a, args, at);
    if ((*a)->kind == Applicable::Kind::gbf) return build(**a, args, at);
    if (args.size() != 1) fail(at.span, "a transformation applies to one collection: " + (*a)->name + "(c)");
    return apply_rewriting(**a, collection(args[0], *at.args[1]), at);
  }

  const std::map<std::string, Value>& declared_parameters(const Applicable& a) const {
    if (a.kind == Applicable::Kind::patch) return program().patch(a.name)->parameters;
    return program().transformation(a.name)->parameters;
  }

  ApplyOptions apply_options(const Applicable& a, const Expr& at) {
    ApplyOptions o;
    o.threads = options.threads;
    o.seed = options.seed;
    o.until_fixpoint = a.fixpoint;
    o.iterations = a.fixpoint ? fixpoint_cap : 1;
    for (const auto& [name, v] : a.options) {
      if (name == "iter") {
        if (std::holds_alternative<std::monostate>(v)) continue;
        o.iterations = integer(v, at);
        if (o.iterations < 0) fail(at.span, "iter = " + std::to_string(o.iterations) + " must be >= 0");
      } else if (name == "strategy") {
        const auto* s = std::get_if<SymbolName>(&v);
        const auto* t = std::get_if<std::string>(&v);
        if (!s && !t) fail(at.span, "strategy = `maximal_parallel, `sequential or `gillespie");
        try {
          o.strategy = parse_strategy(s ? s->name : *t);
        } catch (const ValueError&) {
          fail(at.span,
               "unknown strategy '" + (s ? s->name : *t) + "' (maximal_parallel, sequential, gillespie)");
        }
      } else if (name == "seed") {
        o.seed = static_cast<std::uint64_t>(integer(v, at));
      } else if (!declared_parameters(a).contains(name)) {
        std::vector<std::string> names{"iter", "strategy", "seed", "fixpoint"};
        for (const auto& [p, _] : declared_parameters(a)) names.push_back(p);
        fail(at.span, a.name + " has no option '" + name + "'" + did_you_mean(name, names));
      } else if (const auto* d = std::get_if<double>(&v)) {
        o.parameters[name] = *d;
      } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
        o.parameters[name] = *i;
      } else if (const auto* b = std::get_if<bool>(&v)) {
        o.parameters[name] = *b;
      } else {
        fail(at.span, "option '" + name + "' takes a number or a bool, given " + type_name(v));
      }
    }
    if (options.progress) {
      const std::string what = a.name;
      const std::int64_t total = a.fixpoint ? -1 : o.iterations;
      auto report = options.progress;
      o.progress = [what, total, report](std::int64_t done) { report(what, done, total); };
      o.every = 100;
    }
    return o;
  }

  /// Applies a transformation or patch; the engine's errors (a field the complex
  /// lacks, a dimension it does not have, an edit the map refuses) are reported at
  /// the application, since the program's text is what the user can change.
  RValue apply_rewriting(const Applicable& a, const std::shared_ptr<Complex>& c, const Expr& at) {
    try {
      return apply_rewriting_unchecked(a, c, at);
    } catch (const SyntaxError&) {
      throw;
    } catch (const ValueError& e) {
      fail(at.span, "applying " + a.name + ": " + detail::engine_message(e));
    } catch (const KeyError& e) {
      fail(at.span, "applying " + a.name + ": " + detail::engine_message(e));
    } catch (const IndexError& e) {
      fail(at.span, "applying " + a.name + ": " + detail::engine_message(e));
    }
  }

  RValue apply_rewriting_unchecked(const Applicable& a, const std::shared_ptr<Complex>& c, const Expr& at) {
    const ApplyOptions o = apply_options(a, at);
    const std::pair<std::string, const Complex*> key{a.name, c.get()};
    program().declare_record_types(*c);
    if (a.kind == Applicable::Kind::transformation) {
      const bool seq = is_seq(c);
      auto& compiled = transformations[{seq ? a.name + "@seq" : a.name, c.get()}];
      if (!compiled)
        compiled = std::make_unique<rewrite::CompiledTransformation>(
            seq ? ordered_on_seq(*program().transformation(a.name), at) : *program().transformation(a.name),
            *c);
      topocoll::apply(*c, *compiled, o);
    } else {
      auto& compiled = patches[key];
      if (!compiled) compiled = std::make_unique<rewrite::CompiledPatch>(*program().patch(a.name), *c);
      topocoll::apply(*c, *compiled, o);
    }
    return c;
  }

  /// mechanics[integrator = `paper_euler, dt = 0.01, k = 10.0, mu = 2.0, m = 1.0,
  /// rest = 1.0 or "field", rest_end = ... , ramp = 0.0, drag = 0.0, diagonals = true,
  /// iter = 1](c): the built-in mass-spring mechanics (dynamics::Mechanics), made at
  /// the first call on a collection and stepped `iter` times by each call.
  RValue run_mechanics(const Applicable& a, const std::shared_ptr<Complex>& c, const Expr& at) {
    MechanicsOptions mo;
    mo.threads = options.threads;
    std::int64_t iterations = 1;
    std::ostringstream made_with;
    auto rest = [&](const RValue& v, double& value, std::string& field, const std::string& name) {
      if (const auto* f = std::get_if<std::string>(&v))
        field = *f;
      else
        value = number(v, at);
      made_with << name << "=" << show(v) << ";";
    };
    for (const auto& [name, v] : a.options) {
      if (name == "iter") {
        iterations = integer(v, at);
        if (iterations < 0) fail(at.span, "iter = " + std::to_string(iterations) + " must be >= 0");
        continue;
      }
      if (name == "integrator") {
        const auto* s = std::get_if<SymbolName>(&v);
        if (!s) fail(at.span, "integrator = `paper_euler (a symbol: one of the integrators)");
        try {
          mo.integrator.integrator = parse_integrator(s->name);
        } catch (const ValueError& e) {
          fail(at.span, e.what());
        }
        made_with << "integrator=" << s->name << ";";
      } else if (name == "rest") {
        rest(v, mo.springs.rest_start, mo.springs.rest_start_field, name);
      } else if (name == "rest_end") {
        rest(v, mo.springs.rest_end, mo.springs.rest_end_field, name);
      } else if (name == "diagonals") {
        mo.springs.with_diagonals = boolean(v, at);
        made_with << name << "=" << show(v) << ";";
      } else {
        const double x = number(v, at);
        made_with << name << "=" << show(v) << ";";
        if (name == "dt")
          mo.integrator.set_dt(x);
        else if (name == "k")
          mo.springs.sides.k = mo.springs.diagonals.k = x;
        else if (name == "mu")
          mo.springs.sides.mu = mo.springs.diagonals.mu = x;
        else if (name == "m")
          mo.springs.mass = x;
        else if (name == "ramp")
          mo.springs.ramp_time = x;
        else if (name == "drag")
          mo.springs.drag = x;
        else
          fail(at.span, "mechanics has no option '" + name + "'" +
                            did_you_mean(name, {"integrator", "dt", "k", "mu", "m", "rest", "rest_end",
                                                "ramp", "drag", "diagonals", "iter"}));
      }
    }
    if (mo.springs.rest_end_field.empty() && !a.options.contains("rest_end"))
      mo.springs.rest_end = mo.springs.rest_start;
    MechanicsState& state = mechanics[c.get()];
    if (!state.mechanics) {
      try {
        state.mechanics = std::make_unique<Mechanics>(*c, mo);
      } catch (const ValueError& e) {
        fail(at.span, e.what());
      }
      state.made_with = made_with.str();
    } else if (state.made_with != made_with.str()) {
      fail(at.span, "this collection's mechanics was made with other options (" + state.made_with +
                        "); a collection keeps the mechanics of its first call");
    }
    Mechanics::Run run;
    run.max_steps = iterations;
    if (options.progress && iterations >= 100) {
      auto report = options.progress;
      run.progress = [report, iterations](const Mechanics& m) { report("mechanics", m.steps(), iterations); };
    }
    state.mechanics->run(run);
    return c;
  }

  /// The series a finished run left open are complete: move them into place.
  void close_series() {
    for (const auto& s : open_series)
      if (s->writer) {
        s->writer->close();
        s->writer.reset();
      }
    open_series.clear();
  }

  RValue builtin(const Applicable& b, const std::vector<RValue>& args, const Expr& at) {
    const std::string& n = b.name;
    auto arity = [&](std::size_t lo, std::size_t hi) {
      if (args.size() < lo || args.size() > hi)
        fail(at.span, "'" + n + "' takes " +
                          (lo == hi ? std::to_string(lo) : std::to_string(lo) + " to " + std::to_string(hi)) +
                          (lo == hi && lo == 1 ? " argument" : " arguments") + ", given " +
                          std::to_string(args.size()));
    };
    auto arg = [&](std::size_t i) -> const Expr& { return *at.args[i + 1]; };
    auto count = [&](std::size_t i) {
      const std::int64_t v = integer(args[i], arg(i));
      if (v < 1 || v > 100'000'000)
        fail(arg(i).span, "'" + n + "' needs a count from 1 to 10^8, given " + std::to_string(v));
      return static_cast<CellId>(v);
    };
    auto size_a = [&](std::size_t i) { return args.size() > i ? number(args[i], arg(i)) : 1.0; };
    auto made = [](Complex c) { return RValue(std::make_shared<Complex>(std::move(c))); };
    try {
      if (n == "sheet") return arity(2, 3), made(sheet(count(0), count(1), size_a(2)));
      if (n == "grid") return arity(2, 3), made(grid(count(0), count(1), size_a(2)));
      if (n == "tube") return arity(2, 3), made(closed_ring_of_cubes(count(0), count(1), size_a(2)));
      if (n == "ring") return arity(1, 2), made(ring(count(0), size_a(1)));
      if (n == "line") return arity(1, 2), made(line(count(0), size_a(1)));
      if (n == "icosahedron") return arity(0, 0), made(icosahedron());
      if (n == "cube_surface") return arity(0, 1), made(cube_surface(size_a(0)));
    } catch (const SyntaxError&) {
      throw;
    } catch (const ValueError& e) {
      fail(at.span, detail::engine_message(e));
    }
    if (n == "seq") return arity(0, 0), make_seq({}, {}, at.span);
    if (n == "iota") {
      arity(2, 2);
      const std::int64_t k = integer(args[0], arg(0));
      if (k < 0 || k > 100'000'000)
        fail(arg(0).span, "iota(n, s) needs n from 0 to 10^8, given " + std::to_string(k));
      const auto tail = collection(args[1], arg(1));
      if (!is_seq(tail))
        fail(arg(1).span, "iota(n, s) puts 0, ..., n - 1 before the seq s; this collection is not a seq");
      std::vector<RValue> items;
      for (std::int64_t i = 0; i < k; ++i) items.emplace_back(i);
      for (RValue& x : seq_items(*tail)) items.push_back(std::move(x));
      return make_seq(items, std::vector<const Expr*>(items.size(), &arg(0)), at.span);
    }
    if (n == "load") {
      arity(1, 1);
      const auto* path = std::get_if<std::string>(&args[0]);
      if (!path) fail(arg(0).span, "load takes a file name");
      try {
        if (is_mesh_text(*path)) return made(read_mesh_text(*path));
        const std::string ext = std::filesystem::path(*path).extension().string();
        const bool state = ext == ".h5" || ext == ".hdf5";
        if (!state && options.load_mesh) return made(options.load_mesh(*path));
        if (!state && std::filesystem::exists(*path))
          fail(arg(0).span, "load reads topocoll's HDF5 states (.h5), .obj and .off here; '" + ext +
                                "' files load when the program runs from Python (tc.mgs, with meshio)");
        return made(topocoll::load(*path));
      } catch (const IoError& e) {
        throw IoError(program().source().render(at.span, detail::engine_message(e)));
      }
    }
    if (n == "save") {
      arity(2, 2);
      const auto c = collection(args[0], arg(0));
      const auto* path = std::get_if<std::string>(&args[1]);
      if (!path) fail(arg(1).span, "save(c, \"file.h5\") takes a file name");
      topocoll::save(*c, *path);
      return c;
    }
    if (n == "print") {
      std::string line;
      for (const auto& a : args) line += (line.empty() ? "" : " ") + show(a);
      options.print(line + "\n");
      return std::monostate{};
    }
    if (n == "size") {
      arity(2, 2);
      const auto c = collection(args[0], arg(0));
      const std::int64_t d = integer(args[1], arg(1));
      if (d < 0 || d > c->dimension())
        fail(arg(1).span, "size(c, d): d from 0 to " + std::to_string(c->dimension()));
      return static_cast<std::int64_t>(c->count(static_cast<int>(d)));
    }
    if (n == "set_value") return set_value(args, at);
    if (n == "count") return count_value(args, at);
    if (n == "series" || n == "frame" || n == "close") return time_series(n, args, at);
    if (n == "betti") {
      arity(2, 2);
      const auto c = collection(args[0], arg(0));
      const std::int64_t k = integer(args[1], arg(1));
      const auto b = c->betti();
      if (k < 0 || k >= static_cast<std::int64_t>(b.size()))
        fail(arg(1).span, "betti(c, k): k from 0 to " + std::to_string(b.size() - 1));
      return static_cast<std::int64_t>(b[static_cast<std::size_t>(k)]);
    }
    // Numeric builtins at the toplevel.
    if (n == "min" || n == "max") {
      arity(2, 2);
      const double x = number(args[0], arg(0)), y = number(args[1], arg(1));
      return n == "min" ? std::min(x, y) : std::max(x, y);
    }
    arity(1, 1);
    const double x = number(args[0], arg(0));
    if (n == "sqrt") return std::sqrt(x);
    if (n == "abs") return std::abs(x);
    if (n == "exp") return std::exp(x);
    if (n == "log") return std::log(x);
    if (n == "cos") return std::cos(x);
    if (n == "sin") return std::sin(x);
    if (n == "float") return x;
    if (n == "int") return static_cast<std::int64_t>(x);
    fail(at.span, "unknown builtin '" + n + "'");
  }

  /// G(n1, n2): the GBF's positions as 2-cells (gbf.hpp).
  RValue build(const Applicable& g, const std::vector<RValue>& args, const Expr& at) {
    if (args.size() != 2) fail(at.span, g.name + "(n1, n2) takes the sizes along its first two generators");
    try {
      return std::make_shared<Complex>(detail::build_gbf(*program().gbf(g.name),
                                                         static_cast<CellId>(integer(args[0], *at.args[1])),
                                                         static_cast<CellId>(integer(args[1], *at.args[2]))));
    } catch (const SyntaxError&) {
      throw;
    } catch (const ValueError& e) {
      fail(at.span, detail::engine_message(e));
    }
  }

  /// series("run.h5") opens an HDF5 + XDMF time series, frame(s, c, t) appends the
  /// collection at time t (its topology again only when it changed), close(s)
  /// moves both files into place; a series the program leaves open is closed when
  /// the run ends. (topocoll extensions: MGS writes its output through its own
  /// library.)
  RValue time_series(const std::string& n, const std::vector<RValue>& args, const Expr& at) {
    auto series_of = [&](std::size_t i) {
      const auto* s = std::get_if<std::shared_ptr<Series>>(&args[i]);
      if (!s)
        fail(at.args[i + 1]->span,
             "expected a time series (series(\"run.h5\")), found " + type_name(args[i]));
      if (!(*s)->writer) fail(at.args[i + 1]->span, "this time series is closed");
      return *s;
    };
    try {
      if (n == "series") {
        const auto* path = args.size() == 1 ? std::get_if<std::string>(&args[0]) : nullptr;
        if (!path) fail(at.span, "series(\"run.h5\") takes the HDF5 file's name");
        auto s = std::make_shared<Series>();
        s->writer = std::make_unique<TimeSeriesWriter>(*path);
        open_series.push_back(s);
        return s;
      }
      if (n == "frame") {
        if (args.size() != 3) fail(at.span, "frame(s, c, t) takes a series, a collection and a time");
        const auto s = series_of(0);
        s->writer->write(*collection(args[1], *at.args[2]), number(args[2], *at.args[3]));
        return s;
      }
      if (args.size() != 1) fail(at.span, "close(s) takes a series");
      const auto s = series_of(0);
      s->writer->close();
      s->writer.reset();
      return std::monostate{};
    } catch (const SyntaxError&) {
      throw;
    } catch (const ValueError& e) {
      fail(at.span, detail::engine_message(e));
    } catch (const IoError& e) {
      throw IoError(program().source().render(at.span, detail::engine_message(e)));
    }
  }

  /// count(c, dim, "field", value): how many dim-cells hold the value (a topocoll
  /// extension, for what a program prints).
  RValue count_value(const std::vector<RValue>& args, const Expr& at) {
    if (args.size() != 4) fail(at.span, "count(c, dim, \"field\", value) takes 4 arguments");
    const auto c = collection(args[0], *at.args[1]);
    const std::int64_t d = integer(args[1], *at.args[2]);
    const auto* field = std::get_if<std::string>(&args[2]);
    if (!field) fail(at.args[3]->span, "the field is named by a string");
    if (d < 0 || d > c->dimension()) fail(at.args[2]->span, "no cells of dimension " + std::to_string(d));
    const int dim = static_cast<int>(d);
    if (!c->fields(dim).find(*field))
      fail(at.args[3]->span, "the " + std::to_string(d) + "-cells have no field '" + *field + "'");
    std::int64_t n = 0;
    const Column& column = c->fields(dim).get(*field);
    const bool empty = std::holds_alternative<std::monostate>(args[3]);  // count(..., <undef>)
    for (CellId x = 0; x < c->count(dim); ++x) {
      const bool present = column.present(static_cast<std::size_t>(x));
      if (empty || !present) {
        n += empty && !present ? 1 : 0;
        continue;
      }
      const Value v = c->values().get(dim, x, *field);
      bool same = false;
      if (const auto* s = std::get_if<SymbolName>(&args[3])) {
        const auto* y = std::get_if<Symbol>(&v);
        same = y && c->values().symbols().name(*y) == s->name;
      } else if (const auto* b = std::get_if<bool>(&args[3])) {
        same = std::holds_alternative<bool>(v) && std::get<bool>(v) == *b;
      } else {
        const double want = number(args[3], *at.args[4]);
        if (const auto* x = std::get_if<double>(&v)) same = *x == want;
        if (const auto* i = std::get_if<std::int64_t>(&v)) same = static_cast<double>(*i) == want;
      }
      n += same ? 1 : 0;
    }
    return n;
  }

  /// set_value(c, dim, id, "field", value): a topocoll extension to place initial
  /// values on given cells (the token's start), where MGS would load a file.
  RValue set_value(const std::vector<RValue>& args, const Expr& at) {
    if (args.size() != 5) fail(at.span, "set_value(c, dim, id, \"field\", value) takes 5 arguments");
    const auto c = collection(args[0], *at.args[1]);
    const std::int64_t d = integer(args[1], *at.args[2]);
    const std::int64_t id = integer(args[2], *at.args[3]);
    const auto* field = std::get_if<std::string>(&args[3]);
    if (!field) fail(at.args[4]->span, "the field is named by a string");
    if (d < 0 || d > c->dimension()) fail(at.args[2]->span, "no cells of dimension " + std::to_string(d));
    if (id < 0 || id >= static_cast<std::int64_t>(c->count(static_cast<int>(d))))
      fail(at.args[3]->span, "no " + std::to_string(d) + "-cell " + std::to_string(id));
    Value v;
    FieldType type = FieldType::float64();
    if (const auto* s = std::get_if<SymbolName>(&args[4])) {
      v = c->values().symbols().intern(s->name);
      type = FieldType::symbol();
    } else if (const auto* x = std::get_if<double>(&args[4])) {
      v = *x;
    } else if (const auto* i = std::get_if<std::int64_t>(&args[4])) {
      v = *i;
      type = FieldType::int64();
    } else if (const auto* b = std::get_if<bool>(&args[4])) {
      v = *b;
      type = FieldType::boolean();
    } else {
      fail(at.args[5]->span, "a value is a number, a bool or a symbol");
    }
    const int dim = static_cast<int>(d);
    if (!c->fields(dim).find(*field)) c->fields(dim).add(*field, type);
    c->values().set(dim, static_cast<CellId>(id), *field, v);
    return c;
  }
};

Runner::Runner(const Program& program, RunOptions options)
    : state_(std::make_unique<State>(program, std::move(options))) {}
Runner::~Runner() = default;
Runner::Runner(Runner&&) noexcept = default;
std::mutex& Runner::caller_mutex() const {
  return state_->caller_mutex;
}
Runner& Runner::operator=(Runner&&) noexcept = default;

void Runner::run() {
  state_->stack = std::make_unique<detail::StackGuard>();
  state_->run();
  state_->close_series();
}

void Runner::run_from(const Program& program, std::size_t first) {
  state_->program_ = &program;
  state_->stack = std::make_unique<detail::StackGuard>();
  const auto& decls = program.syntax().decls;
  for (std::size_t i = first; i < decls.size(); ++i) state_->phrase(decls[i]);
}

std::vector<std::string> Runner::collections() const {
  std::vector<std::string> out;
  for (const auto& n : state_->collection_order)
    if (const auto it = state_->globals.find(n);
        it != state_->globals.end() && std::holds_alternative<std::shared_ptr<Complex>>(it->second))
      out.push_back(n);
  return out;
}

Complex& Runner::collection(std::string_view name) {
  const auto it = state_->globals.find(name);
  if (it == state_->globals.end() || !std::holds_alternative<std::shared_ptr<Complex>>(it->second))
    throw KeyError("the program has no collection named '" + std::string(name) + "'");
  return *std::get<std::shared_ptr<Complex>>(it->second);
}

std::string Runner::show(std::string_view name) const {
  const auto it = state_->globals.find(name);
  return it == state_->globals.end() ? std::string() : state_->show(it->second);
}

}  // namespace topocoll::lang
