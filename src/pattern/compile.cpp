// Compiling a transformation: names resolved, types checked, plans made.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/check.hpp"
#include "pattern/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/pattern/compiled.hpp"

namespace topocoll::pattern {

using detail::Node;
using detail::Store;

Element sym(std::string symbol, std::string name) {
  Element e;
  e.name = std::move(name);
  e.symbol = std::move(symbol);
  return e;
}

Element any(std::string name) {
  Element e;
  e.name = std::move(name);
  return e;
}

Element typed(std::string record_type, std::string name) {
  Element e;
  e.name = std::move(name);
  e.record_type = std::move(record_type);
  return e;
}

Element such_that(Expr test, std::string name) {
  Element e;
  e.name = std::move(name);
  e.test = std::move(test);
  return e;
}

Element repeated(Element e, int min_repeat, int max_repeat) {
  e.min_repeat = min_repeat;
  e.max_repeat = max_repeat;
  return e;
}

Replacement Replacement::value(Expr e) {
  Replacement r;
  r.kind = Kind::fuse;
  r.assignments.emplace_back("", std::move(e));  // "" stands for the value field
  return r;
}

Replacement Replacement::fuse_with(std::vector<std::pair<std::string, Expr>> assignments) {
  Replacement r;
  r.kind = Kind::fuse;
  r.assignments = std::move(assignments);
  return r;
}

Replacement Replacement::new_record(std::vector<std::pair<std::string, Expr>> assignments) {
  Replacement r;
  r.kind = Kind::record;
  r.assignments = std::move(assignments);
  return r;
}

Replacement Replacement::copy_of(int element) {
  Replacement r;
  r.kind = Kind::copy;
  r.source = element;
  return r;
}

namespace detail {

int Program::symbol_slot(const std::string& name) {
  auto it = std::find(symbols.begin(), symbols.end(), name);
  if (it != symbols.end()) return static_cast<int>(it - symbols.begin());
  symbols.push_back(name);
  return static_cast<int>(symbols.size()) - 1;
}

int Program::slot(int dim, const std::string& field) {
  for (std::size_t s = 0; s < slots.size(); ++s)
    if (slots[s].first == dim && slots[s].second == field) return static_cast<int>(s);
  slots.emplace_back(dim, field);
  return static_cast<int>(slots.size()) - 1;
}

Binding bind(const Program& program, Complex& complex, const std::map<std::string, Value>& params, int n, int p) {
  Binding b;
  b.n = n;
  b.p = p;
  for (const auto& [dim, field] : program.slots) {
    Column& c = complex.fields(dim).get(field);
    b.columns.push_back(&c);
  }
  for (std::size_t k = 0; k < program.params.size(); ++k) {
    Value v = program.param_defaults[k];
    if (auto it = params.find(program.params[k]); it != params.end()) {
      const Value& given = it->second;
      const bool numeric_ok = std::holds_alternative<double>(v) && std::holds_alternative<std::int64_t>(given);
      TC_REQUIRE(type_of(given) == type_of(v) || numeric_ok, TypeError,
                 "parameter " << program.params[k] << ": a " << type_of(given).name() << " value for a "
                              << type_of(v).name() << " parameter");
      v = numeric_ok ? Value(static_cast<double>(std::get<std::int64_t>(given))) : given;
    }
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, double>) {
            b.param_f.push_back(x);
            b.param_i.push_back(0);
          } else if constexpr (std::is_same_v<T, std::int64_t>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x);
          } else if constexpr (std::is_same_v<T, bool>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x ? 1 : 0);
          } else if constexpr (std::is_same_v<T, Symbol>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x.id);
          } else if constexpr (std::is_same_v<T, CellRef>) {
            b.param_f.push_back(0);
            b.param_i.push_back(x.id);
          } else {
            b.param_f.push_back(0);
            b.param_i.push_back(0);
          }
        },
        v);
  }
  for (const auto& [name, value] : params)
    TC_REQUIRE(std::find(program.params.begin(), program.params.end(), name) != program.params.end(), KeyError,
               "unknown parameter '" << name << "' (the transformation has: "
                                     << [&] {
                                          std::string all;
                                          for (const auto& p2 : program.params) all += (all.empty() ? "" : ", ") + p2;
                                          return all.empty() ? std::string("none") : all;
                                        }()
                                     << ")");
  for (const std::string& s : program.symbols) b.symbol_ids.push_back(complex.values().symbols().intern(s).id);
  b.view = complex.view().get();
  b.nodes = program.nodes.size();
  return b;
}

}  // namespace detail

namespace {

bool numeric(FieldType t) { return t == FieldType::float64() || t == FieldType::int64(); }
Store store_of(FieldType t) { return t == FieldType::float64() ? Store::f64 : Store::i64; }

/// Compiles expressions of one rule (or one element test) with its error context.
class Compiler {
 public:
  Compiler(detail::Program& program, Complex& complex, const Transformation& t, const std::vector<Element>& pattern)
      : program_(program), complex_(complex), t_(t), pattern_(pattern) {}

  /// Which elements an expression may read, and where the errors point.
  struct Scope {
    std::string where;                   // "rule 'r', element 2" ...
    int only_element = -1;               // >= 0: a test, of that element only
    int repeated_ok = -1;                // a repeated element that may be read (its replacement)
  };

  const Node* compile(const Expr& e, const Scope& scope) {
    scope_ = &scope;
    frames_.clear();
    return walk(e);
  }

 private:
  struct Frame {
    int item_dim;
    std::vector<std::string> names;
    std::vector<FieldType> types;
  };

  [[noreturn]] void fail(const std::string& what) const {
    TC_FAIL(ValueError, "transformation '" << t_.name << "', " << scope_->where << ": " << what);
  }
  [[noreturn]] void fail_type(const std::string& what) const {
    TC_FAIL(TypeError, "transformation '" << t_.name << "', " << scope_->where << ": " << what);
  }

  Node* node(const ExprNode& e, FieldType type) {
    auto n = std::make_unique<Node>();
    n->kind = e.kind;
    n->op = e.op;
    n->over = e.over;
    n->type = type;
    n->store = store_of(type);
    n->element = e.element;
    n->id = static_cast<int>(program_.nodes.size());
    n->uniform = e.kind == ExprNode::Kind::constant || e.kind == ExprNode::Kind::symbol ||
                 e.kind == ExprNode::Kind::parameter;
    program_.nodes.push_back(std::move(n));
    return program_.nodes.back().get();
  }

  FieldType field_type(int dim, const std::string& name, const char* role) const {
    const Column* c = complex_.fields(dim).find(name);
    if (!c) {
      std::string all;
      for (const auto& f : complex_.fields(dim).names()) all += (all.empty() ? "" : ", ") + f;
      TC_FAIL(KeyError, "transformation '" << t_.name << "', " << scope_->where << ": " << role << " reads field '"
                                           << name << "', which the " << dim << "-cells do not have (fields: "
                                           << (all.empty() ? "none" : all) << ")");
    }
    if (c->type().kind() == FieldKind::vector)
      fail_type("field '" + name + "' is a " + c->type().name() + ": vector fields cannot be computed on in expressions");
    return c->type();
  }

  void check_element(int k) const {
    if (k < 0 || static_cast<std::size_t>(k) >= pattern_.size())
      fail("element " + std::to_string(k) + " does not exist (the pattern has " + std::to_string(pattern_.size()) +
           " elements)");
    if (scope_->only_element >= 0 && k != scope_->only_element)
      fail("the test of element " + std::to_string(scope_->only_element) + " reads element " + std::to_string(k) +
           "; a test reads its own element only (use the rule's guard)");
    const Element& el = pattern_[static_cast<std::size_t>(k)];
    const bool repeated = el.max_repeat != 1 || el.min_repeat != 1;
    if (repeated && k != scope_->repeated_ok && k != scope_->only_element)
      fail("element " + std::to_string(k) + " is repeated (x+ / x*): only its own test and replacement may read it");
  }

  const Node* walk(const Expr& e) {
    using K = ExprNode::Kind;
    if (!e) fail("an expression is missing");
    const Key key{e.get(), scope_->only_element, scope_->repeated_ok};
    auto memo = done_.find(key);
    if (memo != done_.end() && frames_.empty()) return memo->second;
    Node* out = nullptr;
    switch (e->kind) {
      case K::constant: {
        const FieldType t = type_of(e->value);
        if (t.kind() == FieldKind::vector) fail_type("vector constants cannot be computed on");
        out = node(*e, t);
        std::visit(
            [&](const auto& x) {
              using T = std::decay_t<decltype(x)>;
              if constexpr (std::is_same_v<T, double>) out->f = x;
              else if constexpr (std::is_same_v<T, std::int64_t>) out->i = x;
              else if constexpr (std::is_same_v<T, bool>) out->i = x ? 1 : 0;
              else if constexpr (std::is_same_v<T, Symbol>) out->i = x.id;
              else if constexpr (std::is_same_v<T, CellRef>) out->i = x.id;
            },
            e->value);
        break;
      }
      case K::symbol:
        out = node(*e, FieldType::symbol());
        out->slot = program_.symbol_slot(e->name);
        break;
      case K::parameter: {
        auto it = t_.parameters.find(e->name);
        if (it == t_.parameters.end()) {
          std::string all;
          for (const auto& [n, v] : t_.parameters) all += (all.empty() ? "" : ", ") + n;
          TC_FAIL(KeyError, "transformation '" << t_.name << "', " << scope_->where << ": unknown parameter '"
                                               << e->name << "' (parameters: " << (all.empty() ? "none" : all) << ")");
        }
        out = node(*e, type_of(it->second));
        auto pos = std::find(program_.params.begin(), program_.params.end(), e->name);
        if (pos == program_.params.end()) {
          program_.params.push_back(e->name);
          program_.param_defaults.push_back(it->second);
          pos = program_.params.end() - 1;
        }
        out->param = static_cast<int>(pos - program_.params.begin());
        break;
      }
      case K::field: {
        check_element(e->element);
        out = node(*e, field_type(t_.n, e->name, "an expression"));
        out->slot = program_.slot(t_.n, e->name);
        break;
      }
      case K::cell:
        check_element(e->element);
        out = node(*e, FieldType::cell(t_.n));
        break;
      case K::cell_field: {
        const Node* ref = walk(e->args[0]);
        if (ref->type.kind() != FieldKind::cell)
          fail_type("self.(x)." + e->name + " needs a cell, and x is a " + ref->type.name());
        out = node(*e, field_type(ref->type.cell_dim(), e->name, "self.(...)"));
        out->slot = program_.slot(ref->type.cell_dim(), e->name);
        out->args = {ref};
        break;
      }
      case K::unary: {
        const Node* a = walk(e->args[0]);
        FieldType t = a->type;
        switch (e->op) {
          case Op::neg:
          case Op::abs:
            if (!numeric(t)) fail_type(std::string("unary ") + (e->op == Op::neg ? "-" : "abs") + " of a " + t.name());
            break;
          case Op::logical_not:
            if (t != FieldType::boolean()) fail_type("not of a " + t.name() + " (needs a bool)");
            break;
          case Op::sqrt:
          case Op::to_float:
            if (!numeric(t)) fail_type("sqrt/float of a " + t.name());
            t = FieldType::float64();
            break;
          default: fail("not a unary operator");
        }
        out = node(*e, t);
        out->args = {a};
        break;
      }
      case K::binary: {
        const Node* a = walk(e->args[0]);
        const Node* b = walk(e->args[1]);
        const FieldType ta = a->type, tb = b->type;
        FieldType t = FieldType::boolean();
        switch (e->op) {
          case Op::add:
          case Op::sub:
          case Op::mul:
          case Op::min:
          case Op::max:
            if (!numeric(ta) || !numeric(tb)) fail_type("arithmetic on a " + ta.name() + " and a " + tb.name());
            t = ta == FieldType::int64() && tb == FieldType::int64() ? FieldType::int64() : FieldType::float64();
            break;
          case Op::div:
            if (!numeric(ta) || !numeric(tb)) fail_type("division of a " + ta.name() + " by a " + tb.name());
            t = FieldType::float64();
            break;
          case Op::eq:
          case Op::ne:
            if (!(numeric(ta) && numeric(tb)) && !(ta == tb))
              fail_type("comparing a " + ta.name() + " with a " + tb.name());
            break;
          case Op::lt:
          case Op::le:
          case Op::gt:
          case Op::ge:
            if (!numeric(ta) || !numeric(tb)) fail_type("ordering a " + ta.name() + " and a " + tb.name());
            break;
          case Op::logical_and:
          case Op::logical_or:
            if (ta != FieldType::boolean() || tb != FieldType::boolean())
              fail_type("logic on a " + ta.name() + " and a " + tb.name() + " (needs bools)");
            break;
          default: fail("not a binary operator");
        }
        out = node(*e, t);
        out->args = {a, b};
        break;
      }
      case K::select: {
        const Node* c = walk(e->args[0]);
        const Node* x = walk(e->args[1]);
        const Node* y = walk(e->args[2]);
        if (c->type != FieldType::boolean()) fail_type("the condition of an if is a " + c->type.name() + ", not a bool");
        FieldType t = x->type;
        if (numeric(x->type) && numeric(y->type)) {
          if (x->type != y->type) t = FieldType::float64();
        } else if (x->type != y->type) {
          fail_type("the branches of an if are a " + x->type.name() + " and a " + y->type.name());
        }
        out = node(*e, t);
        out->args = {c, x, y};
        break;
      }
      case K::fold: {
        check_element(e->element);
        const int D = complex_.dimension();
        int item_dim = t_.n;
        const char* kind = "neighborsfold";
        if (e->over == FoldOver::faces) {
          item_dim = t_.n - 1;
          kind = "facesfold";
        } else if (e->over == FoldOver::cofaces) {
          item_dim = t_.n + 1;
          kind = "cofacesfold";
        }
        if (item_dim < 0 || item_dim > D)
          fail(std::string(kind) + " over " + std::to_string(t_.n) + "-cells visits " + std::to_string(item_dim) +
               "-cells, and a " + std::to_string(D) + "-complex has none");
        if (!frames_.empty()) fail(std::string(kind) + " inside the step of another fold is not supported");
        const std::size_t k = e->names.size();
        Frame frame{item_dim, e->names, {}};
        std::vector<const Node*> init;
        for (std::size_t a = 0; a < k; ++a) {
          init.push_back(walk(e->args[a]));
          frame.types.push_back(init.back()->type);
        }
        frames_.push_back(frame);
        std::vector<const Node*> step;
        for (std::size_t a = 0; a < k; ++a) {
          step.push_back(walk(e->args[k + a]));
          const FieldType si = step.back()->type, ii = frame.types[a];
          // An accumulator keeps the type of its initial value; an int64 step of a
          // float64 accumulator is converted.
          const bool promoted = ii == FieldType::float64() && si == FieldType::int64();
          if (!(si == ii) && !promoted)
            fail_type(std::string(kind) + ": accumulator '" + e->names[a] + "' starts as a " + ii.name() +
                 " and steps to a " + si.name() +
                 (ii == FieldType::int64() && si == FieldType::float64() ? " (start it at 0.0)" : ""));
        }
        frames_.pop_back();
        out = node(*e, FieldType::boolean());
        out->item_dim = item_dim;
        out->init = init;
        out->step = step;
        for (std::size_t a = 0; a < k; ++a) out->acc_store.push_back(store_of(frame.types[a]));
        flatten(out);
        folds_[out] = frame;
        break;
      }
      case K::fold_result: {
        const Node* f = walk(e->args[0]);
        const Frame& frame = folds_.at(f);
        auto pos = std::find(frame.names.begin(), frame.names.end(), e->name);
        if (pos == frame.names.end()) fail("the fold has no accumulator '" + e->name + "'");
        const auto a = static_cast<std::size_t>(pos - frame.names.begin());
        out = node(*e, frame.types[a]);
        out->acc = static_cast<int>(a);
        out->args = {f};
        break;
      }
      case K::accumulator: {
        if (frames_.empty()) fail("acc." + e->name + " outside a fold");
        const Frame& frame = frames_.back();
        auto pos = std::find(frame.names.begin(), frame.names.end(), e->name);
        if (pos == frame.names.end()) fail("the fold has no accumulator '" + e->name + "'");
        const auto a = static_cast<std::size_t>(pos - frame.names.begin());
        out = node(*e, frame.types[a]);
        out->acc = static_cast<int>(a);
        out->in_frame = true;
        break;
      }
      case K::item_field: {
        if (frames_.empty()) fail("item." + e->name + " outside a fold");
        const int dim = frames_.back().item_dim;
        out = node(*e, field_type(dim, e->name, "a fold"));
        out->slot = program_.slot(dim, e->name);
        out->in_frame = true;
        break;
      }
      case K::item_cell:
        if (frames_.empty()) fail("the item of a fold, outside a fold");
        out = node(*e, FieldType::cell(frames_.back().item_dim));
        out->in_frame = true;
        break;
    }
    for (const Node* a : out->args)
      if (a->in_frame) out->in_frame = true;
    if (!out->in_frame && frames_.empty()) done_[key] = out;
    return out;
  }

  Node* derived(ExprNode::Kind kind, Op op, FieldType type, std::vector<const Node*> args) {
    ExprNode e{kind};
    e.op = op;
    Node* n = node(e, type);
    n->args = std::move(args);
    for (const Node* a : n->args) n->in_frame = n->in_frame || a->in_frame;
    return n;
  }

  static bool reads_element(const Node* n) {
    if (n->kind == ExprNode::Kind::field || n->kind == ExprNode::Kind::cell) return true;
    for (const Node* a : n->args)
      if (reads_element(a)) return true;
    return false;
  }

  static bool reads_accumulator(const Node* n) {
    if (n->kind == ExprNode::Kind::accumulator) return true;
    for (const Node* a : n->args)
      if (reads_accumulator(a)) return true;
    return false;
  }

  /// step == acc(a) (op) term with term free of accumulators, possibly under
  /// selects with acc-free conditions (if c then acc - x else acc + y is
  /// acc + (if c then -x else y), exactly in IEEE arithmetic).
  struct Flat {
    Op op;
    const Node* term;
    bool acc_left;
  };
  std::optional<Flat> flat_step(const Node* s, int a) {
    using K = ExprNode::Kind;
    auto is_acc = [a](const Node* n) { return n->kind == K::accumulator && n->acc == a; };
    if (s->kind == K::binary) {
      const Node* x = s->args[0];
      const Node* y = s->args[1];
      switch (s->op) {
        case Op::add:
        case Op::mul:
        case Op::min:
        case Op::max:
        case Op::logical_and:
        case Op::logical_or:
          if (is_acc(x) && !reads_accumulator(y)) return Flat{s->op, y, true};
          if (is_acc(y) && !reads_accumulator(x)) return Flat{s->op, x, false};
          return std::nullopt;
        case Op::sub:
          if (is_acc(x) && !reads_accumulator(y)) return Flat{Op::add, derived(K::unary, Op::neg, y->type, {y}), true};
          return std::nullopt;
        default: return std::nullopt;
      }
    }
    if (s->kind == K::select && !reads_accumulator(s->args[0])) {
      auto t = flat_step(s->args[1], a), f = flat_step(s->args[2], a);
      if (!t || !f || t->op != f->op || t->acc_left != f->acc_left) return std::nullopt;
      FieldType type = t->term->type;
      if (t->term->type != f->term->type) type = FieldType::float64();
      return Flat{t->op, derived(K::select, Op::add, type, {s->args[0], t->term, f->term}), t->acc_left};
    }
    return std::nullopt;
  }

  void flatten(Node* fold) {
    std::vector<Flat> flats;
    for (std::size_t a = 0; a < fold->step.size(); ++a) {
      // The arithmetic must be the step's own: an accumulator of the step's storage.
      const Node* s = fold->step[a];
      auto f = flat_step(s, static_cast<int>(a));
      if (!f || store_of(s->type) != fold->acc_store[a] ||
          (fold->acc_store[a] == Store::i64 && f->term->store != Store::i64))
        return;
      flats.push_back(*f);
    }
    fold->flat = true;
    for (const Flat& f : flats) {
      fold->terms_read_elements = fold->terms_read_elements || reads_element(f.term);
      fold->flat_op.push_back(f.op);
      fold->flat_term.push_back(f.term);
      fold->acc_left.push_back(f.acc_left ? 1 : 0);
    }
  }

  detail::Program& program_;
  Complex& complex_;
  const Transformation& t_;
  const std::vector<Element>& pattern_;
  const Scope* scope_ = nullptr;
  std::vector<Frame> frames_;
  // Shared subexpressions compile once per scope (and then evaluate once per batch).
  struct Key {
    const ExprNode* e;
    int only, repeated;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<const void*>()(k.e) ^ (static_cast<std::size_t>(k.only + 7) * 0x9E3779B97F4A7C15ull) ^
             static_cast<std::size_t>(k.repeated + 3);
    }
  };
  std::unordered_map<Key, const Node*, KeyHash> done_;
  std::unordered_map<const Node*, Frame> folds_;
};

}  // namespace

CompiledTransformation::CompiledTransformation(const Transformation& t, Complex& complex)
    : source_(t), program_(std::make_unique<detail::Program>()) {
  const int D = complex.dimension();
  TC_REQUIRE(t.n >= 0 && t.n <= D, ValueError,
             "transformation '" << t.name << "': n = " << t.n << " is not a dimension of this " << D << "-complex");
  TC_REQUIRE(t.p >= 0 && t.p <= D && t.p != t.n, ValueError,
             "transformation '" << t.name << "': the neighbourhood p = " << t.p << " is invalid for n = " << t.n
                                << " in a " << D << "-complex (p must be in 0.." << D << " and differ from n)");
  TC_REQUIRE(!t.rules.empty(), ValueError, "transformation '" << t.name << "' has no rule");
  check_identifier(t.value_field, "value field");
  const Column* value_column = complex.fields(t.n).find(t.value_field);
  for (std::size_t r = 0; r < t.rules.size(); ++r) {
    const Rule& rule = t.rules[r];
    auto cr = std::make_unique<detail::CompiledRule>();
    cr->name = rule.name.empty() ? "rule " + std::to_string(r + 1) : rule.name;
    const std::string where = rule.name.empty() ? cr->name : "rule '" + cr->name + "'";
    TC_REQUIRE(!rule.pattern.empty(), ValueError, "transformation '" << t.name << "', " << where << ": empty pattern");
    TC_REQUIRE(std::isfinite(rule.rate) && rule.rate >= 0, ValueError,
               "transformation '" << t.name << "', " << where << ": rate " << rule.rate << " must be finite and >= 0");
    Compiler compiler(*program_, complex, t, rule.pattern);
    bool any_plain = false;
    for (std::size_t k = 0; k < rule.pattern.size(); ++k) {
      const Element& el = rule.pattern[k];
      detail::CompiledElement ce;
      ce.name = el.name;
      TC_REQUIRE(el.min_repeat >= 0 && el.max_repeat >= std::max(1, el.min_repeat), ValueError,
                 "transformation '" << t.name << "', " << where << ", element " << k << ": repetition "
                                    << el.min_repeat << ".." << el.max_repeat << " is invalid");
      ce.min_repeat = el.min_repeat;
      ce.max_repeat = el.max_repeat;
      any_plain = any_plain || !ce.repeated();
      if (el.symbol) {
        TC_REQUIRE(!value_column || value_column->type() == FieldType::symbol(), TypeError,
                   "transformation '" << t.name << "', " << where << ", element " << k << ": '" << *el.symbol
                                      << " tests the value field '" << t.value_field << "', which is a "
                                      << value_column->type().name() << ", not a symbol");
        ce.symbol = program_->symbol_slot(*el.symbol);
        if (!value_column) ce.never = true;
        else cr->value_slot = program_->slot(t.n, t.value_field);
      }
      if (!el.record_type.empty()) {
        const RecordType* type = complex.values().record_types().find(el.record_type);
        TC_REQUIRE(type, KeyError,
                   "transformation '" << t.name << "', " << where << ", element " << k << ": unknown record type '"
                                      << el.record_type << "'");
        for (const auto& [f, ft] : type->fields) {
          const Column* c = complex.fields(t.n).find(f);
          if (!c || c->type() != ft) ce.never = true;
          else ce.type_fields.emplace_back(program_->slot(t.n, f), ft);
        }
      }
      if (el.test) {
        Compiler::Scope scope{where + ", element " + std::to_string(k), static_cast<int>(k), static_cast<int>(k)};
        ce.test = compiler.compile(el.test, scope);
        TC_REQUIRE(ce.test->type == FieldType::boolean(), TypeError,
                   "transformation '" << t.name << "', " << where << ", element " << k << ": the test is a "
                                      << ce.test->type.name() << ", not a bool");
      }
      cr->elements.push_back(std::move(ce));
    }
    TC_REQUIRE(any_plain, ValueError,
               "transformation '" << t.name << "', " << where
                                  << ": every element is repeated; a pattern needs one plain element to anchor");
    if (rule.guard) {
      Compiler::Scope scope{where + ", guard", -1, -1};
      cr->guard = compiler.compile(rule.guard, scope);
      TC_REQUIRE(cr->guard->type == FieldType::boolean(), TypeError,
                 "transformation '" << t.name << "', " << where << ": the guard is a " << cr->guard->type.name()
                                    << ", not a bool");
    }
    cr->guard_function = rule.guard_function;
    cr->function = rule.function;
    cr->rate = rule.rate;
    if (!rule.function) {
      TC_REQUIRE(rule.replacement.size() == rule.pattern.size(), ValueError,
                 "transformation '" << t.name << "', " << where << ": the right-hand side has "
                                    << rule.replacement.size() << " values for a pattern of " << rule.pattern.size()
                                    << " elements");
      for (std::size_t k = 0; k < rule.replacement.size(); ++k) {
        const Replacement& rep = rule.replacement[k];
        const std::string rw = where + ", replacement of element " + std::to_string(k);
        detail::CompiledReplacement c;
        c.kind = rep.kind;
        if (rep.kind == Replacement::Kind::copy) {
          TC_REQUIRE(rep.source >= 0 && static_cast<std::size_t>(rep.source) < rule.pattern.size(), ValueError,
                     "transformation '" << t.name << "', " << rw << ": copies element " << rep.source
                                        << ", which does not exist");
          TC_REQUIRE(!cr->elements[static_cast<std::size_t>(rep.source)].repeated() && !cr->elements[k].repeated(),
                     ValueError, "transformation '" << t.name << "', " << rw << ": a repeated element cannot be copied");
          c.source = rep.source;
        }
        for (const auto& [target, e] : rep.assignments) {
          const std::string name = target.empty() ? t.value_field : target;
          check_identifier(name, "field");
          Compiler::Scope scope{rw + ", field " + name, -1, static_cast<int>(k)};
          const Node* value = compiler.compile(e, scope);
          FieldType type = value->type;
          if (const Column* existing = complex.fields(t.n).find(name)) {
            const bool promote = existing->type() == FieldType::float64() && value->type == FieldType::int64();
            TC_REQUIRE(existing->type() == value->type || promote, TypeError,
                       "transformation '" << t.name << "', " << rw << ": field '" << name << "' is a "
                                          << existing->type().name() << ", and the value a " << value->type.name());
            type = existing->type();
          } else {
            auto prior = std::find_if(created_.begin(), created_.end(), [&](const auto& x) { return x.first == name; });
            if (prior == created_.end()) created_.emplace_back(name, type);
            else
              TC_REQUIRE(prior->second == type, TypeError,
                         "transformation '" << t.name << "', " << rw << ": field '" << name << "' is created as a "
                                            << prior->second.name() << " and here as a " << type.name());
          }
          c.assignments.push_back({name, -1, type, value});
        }
        cr->replacements.push_back(std::move(c));
      }
    } else {
      TC_REQUIRE(rule.replacement.empty(), ValueError,
                 "transformation '" << t.name << "', " << where << ": a rule has a built-in right-hand side or a "
                                                                   "function, not both");
    }
    rules_.push_back(std::move(cr));
  }
  // Float fields read through the same cell reference are gathered together.
  {
    std::map<const Node*, std::vector<Node*>> by_ref;
    for (auto& n : program_->nodes)
      if (n->kind == ExprNode::Kind::cell_field && n->store == Store::f64) by_ref[n->args[0]].push_back(n.get());
    for (auto& [ref, group] : by_ref)
      if (group.size() > 1)
        for (Node* n : group) n->gather_group.assign(group.begin(), group.end());
  }
  // The fields the replacements create exist from now on (absent on every cell until
  // written), so that transformations compiled after this one can read them.
  for (const auto& [name, type] : created_) complex.fields(t.n).add(name, type, false);
  // Slots of the fields the replacements write.
  for (auto& cr : rules_)
    for (auto& rep : cr->replacements)
      for (auto& a : rep.assignments) a.slot = program_->slot(t.n, a.field);

  // Plans: the anchor is, at run time, the element with a symbol test whose symbol
  // the fewest cells hold (from the symbol index); without one, the first element
  // with a test, scanned over every cell.
  for (std::size_t r = 0; r < rules_.size(); ++r) {
    detail::CompiledRule& cr = *rules_[r];
    std::vector<std::pair<int, int>> ranked;  // (cost class, element)
    for (std::size_t k = 0; k < cr.elements.size(); ++k) {
      const auto& el = cr.elements[k];
      if (el.repeated()) continue;
      const int cost = el.symbol >= 0 ? 0 : el.test ? 1 : !el.type_fields.empty() ? 2 : 3;
      ranked.emplace_back(cost, static_cast<int>(k));
    }
    std::stable_sort(ranked.begin(), ranked.end());
    for (auto [cost, k] : ranked) cr.anchor_order.push_back(k);
    const Rule& rule = t.rules[r];
    std::vector<std::string> names;
    for (const Element& el : rule.pattern) names.push_back(el.name);
    auto show = [&](const Expr& e) { return to_string(e, names); };
    std::ostringstream line;
    line << cr.name << ": <" << t.n << "," << t.p << ">-path of " << cr.elements.size() << " element"
         << (cr.elements.size() > 1 ? "s" : "");
    cr.plan.push_back(line.str());
    const int a0 = cr.anchor_order[0];
    const auto& first = cr.elements[static_cast<std::size_t>(a0)];
    std::ostringstream anchor;
    if (first.symbol >= 0) {
      anchor << "  anchor: the element with a symbol test whose symbol fewest cells hold, from the symbol index of "
             << t.value_field << " (candidates:";
      for (int k : cr.anchor_order)
        if (cr.elements[static_cast<std::size_t>(k)].symbol >= 0)
          anchor << " element " << k << " '" << *rule.pattern[static_cast<std::size_t>(k)].symbol;
      anchor << ")";
    } else {
      anchor << "  anchor: element " << a0 << ", scanning every " << t.n << "-cell"
             << (first.test ? " with its test " + show(rule.pattern[static_cast<std::size_t>(a0)].test)
                 : first.type_fields.empty() ? " (a wildcard: every cell is a candidate)"
                                             : " of its record type");
    }
    cr.plan.push_back(anchor.str());
    if (cr.elements.size() > 1)
      cr.plan.push_back("  then: extend right from the anchor, then left, through the " + std::to_string(t.p) +
                        "-neighbour CSR of the view; never revisit a cell; skip consumed cells");
    for (std::size_t k = 0; k < cr.elements.size(); ++k) {
      const Element& el = rule.pattern[k];
      std::ostringstream e;
      e << "  element " << k << (el.name.empty() ? "" : " (" + el.name + ")") << ":";
      if (el.symbol) e << " '" << *el.symbol;
      if (!el.record_type.empty()) e << " :" << el.record_type;
      if (el.test) e << " test " << show(el.test);
      if (cr.elements[k].repeated())
        e << " repeated " << el.min_repeat << ".." << el.max_repeat << " (greedy, smallest-id neighbour first)";
      if (el.wildcard() && !cr.elements[k].repeated()) e << " any cell";
      cr.plan.push_back(e.str());
    }
    if (cr.guard) cr.plan.push_back("  guard: " + show(rule.guard));
    if (cr.guard_function) cr.plan.push_back("  guard: a function, called per match on one thread");
    if (cr.function) {
      cr.plan.push_back("  replacement: a function, called per match on one thread");
    } else {
      cr.plan.push_back("  replacement (built-in, evaluated column-wise over the batch of matches):");
      for (std::size_t k = 0; k < rule.replacement.size(); ++k) {
        const Replacement& rep = rule.replacement[k];
        std::ostringstream e;
        const std::string self = names[k].empty() ? "$" + std::to_string(k) : names[k];
        e << "    element " << k << " := ";
        switch (rep.kind) {
          case Replacement::Kind::keep: e << self; break;
          case Replacement::Kind::copy:
            e << (names[static_cast<std::size_t>(rep.source)].empty() ? "$" + std::to_string(rep.source)
                                                                      : names[static_cast<std::size_t>(rep.source)]);
            break;
          case Replacement::Kind::fuse:
          case Replacement::Kind::record: {
            ExprPrinter printer(names);
            for (const auto& a : rep.assignments) printer.share(a.second);
            std::vector<std::string> values;
            for (const auto& a : rep.assignments) values.push_back(printer(a.second));
            for (const auto& [let, value] : printer.lets()) cr.plan.push_back("      let " + let + " = " + value);
            if (rep.kind == Replacement::Kind::fuse) e << self << " + ";
            e << "{";
            for (std::size_t i = 0; i < values.size(); ++i) {
              const std::string& target = rep.assignments[i].first;
              e << (i ? ", " : "") << (target.empty() ? t.value_field : target) << " = " << values[i];
            }
            e << "}";
            break;
          }
        }
        cr.plan.push_back(e.str());
      }
    }
  }
}

CompiledTransformation::~CompiledTransformation() = default;
CompiledTransformation::CompiledTransformation(CompiledTransformation&&) noexcept = default;
CompiledTransformation& CompiledTransformation::operator=(CompiledTransformation&&) noexcept = default;

std::size_t CompiledTransformation::rules() const { return rules_.size(); }
const detail::CompiledRule& CompiledTransformation::rule(std::size_t r) const { return *rules_.at(r); }

std::string CompiledTransformation::explain() const {
  std::ostringstream out;
  out << "transformation '" << source_.name << "' on " << source_.n << "-cells, " << source_.p
      << "-neighbours; rules tried in order\n";
  for (const auto& cr : rules_)
    for (const auto& line : cr->plan) out << line << "\n";
  return out.str();
}

}  // namespace topocoll::pattern
