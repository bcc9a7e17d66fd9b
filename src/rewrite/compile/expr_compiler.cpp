// Compiling rule expressions: names resolved to slots, types checked, folds
// classified (flat or wavefront).
#include "rewrite/compile/expr_compiler.hpp"

#include <algorithm>
#include <variant>

namespace topocoll::rewrite::detail {

const Node* ExprCompiler::compile(const Expr& e, const Scope& scope) {
  scope_ = &scope;
  frames_.clear();
  return walk(e);
}

void ExprCompiler::fail(const std::string& what) const {
  TC_FAIL(ValueError, ctx_.what << ", " << scope_->where << ": " << what);
}

void ExprCompiler::fail_type(const std::string& what) const {
  TC_FAIL(TypeError, ctx_.what << ", " << scope_->where << ": " << what);
}

Node* ExprCompiler::node(const ExprNode& e, FieldType type) {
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

FieldType ExprCompiler::field_type(int dim, const std::string& name, const char* role) const {
  const Column* c = complex_.fields(dim).find(name);
  if (!c) {
    std::string all;
    for (const auto& f : complex_.fields(dim).names()) all += (all.empty() ? "" : ", ") + f;
    TC_FAIL(KeyError, ctx_.what << ", " << scope_->where << ": " << role << " reads field '" << name
                                << "', which the " << dim
                                << "-cells do not have (fields: " << (all.empty() ? "none" : all) << ")");
  }
  if (c->type().kind() == FieldKind::vector)
    fail_type("field '" + name + "' is a " + c->type().name() +
              ": vector fields cannot be computed on in expressions");
  return c->type();
}

void ExprCompiler::check_element(int k) const {
  const std::string word = ctx_.element_word;
  if (k < 0 || static_cast<std::size_t>(k) >= ctx_.dims.size())
    fail(word + " " + std::to_string(k) + " does not exist (the pattern has " +
         std::to_string(ctx_.dims.size()) + " " + word + "s)");
  if (scope_->only_element >= 0 && k != scope_->only_element)
    fail("the test of " + word + " " + std::to_string(scope_->only_element) + " reads " + word + " " +
         std::to_string(k) + "; a test reads its own " + word + " only (use " + ctx_.guard_word + ")");
  const bool repeated = ctx_.repeated[static_cast<std::size_t>(k)] != 0;
  if (repeated && k != scope_->repeated_ok && k != scope_->only_element)
    fail("element " + std::to_string(k) +
         " is repeated (x+ / x*): only its own test and replacement may read it");
}

const Node* ExprCompiler::walk(const Expr& e) {
  using K = ExprNode::Kind;
  if (!e) fail("an expression is missing");
  const Key key{e.get(), scope_->only_element, scope_->repeated_ok};
  auto memo = done_.find(key);
  if (memo != done_.end() && frames_.empty()) return memo->second;
  Node* out = nullptr;
  switch (e->kind) {
    case K::constant:
      out = walk_constant(*e);
      break;
    case K::symbol:
      out = walk_symbol(*e);
      break;
    case K::parameter:
      out = walk_parameter(*e);
      break;
    case K::field:
      out = walk_field(*e);
      break;
    case K::cell:
      out = walk_cell(*e);
      break;
    case K::cell_field:
      out = walk_cell_field(*e);
      break;
    case K::unary:
      out = walk_unary(*e);
      break;
    case K::binary:
      out = walk_binary(*e);
      break;
    case K::select:
      out = walk_select(*e);
      break;
    case K::fold:
      out = walk_fold(*e);
      break;
    case K::fold_result:
      out = walk_fold_result(*e);
      break;
    case K::accumulator:
      out = walk_accumulator(*e);
      break;
    case K::item_field:
      out = walk_item_field(*e);
      break;
    case K::item_cell:
      out = walk_item_cell(*e);
      break;
    case K::present:
      out = walk_present(*e);
      break;
  }
  for (const Node* a : out->args)
    if (a->in_frame) out->in_frame = true;
  if (!out->in_frame && frames_.empty()) done_[key] = out;
  return out;
}

Node* ExprCompiler::walk_constant(const ExprNode& e) {
  const FieldType t = type_of(e.value);
  if (t.kind() == FieldKind::vector) fail_type("vector constants cannot be computed on");
  Node* out = node(e, t);
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>)
          out->f = x;
        else if constexpr (std::is_same_v<T, std::int64_t>)
          out->i = x;
        else if constexpr (std::is_same_v<T, bool>)
          out->i = x ? 1 : 0;
        else if constexpr (std::is_same_v<T, Symbol>)
          out->i = x.id;
        else if constexpr (std::is_same_v<T, CellRef>)
          out->i = x.id;
      },
      e.value);
  return out;
}

Node* ExprCompiler::walk_symbol(const ExprNode& e) {
  Node* out = node(e, FieldType::symbol());
  out->slot = program_.symbol_slot(e.name);
  return out;
}

Node* ExprCompiler::walk_parameter(const ExprNode& e) {
  auto it = (*ctx_.parameters).find(e.name);
  if (it == (*ctx_.parameters).end()) {
    std::string all;
    for (const auto& [n, v] : (*ctx_.parameters)) all += (all.empty() ? "" : ", ") + n;
    TC_FAIL(KeyError, ctx_.what << ", " << scope_->where << ": unknown parameter '" << e.name
                                << "' (parameters: " << (all.empty() ? "none" : all) << ")");
  }
  Node* out = node(e, type_of(it->second));
  auto pos = std::find(program_.params.begin(), program_.params.end(), e.name);
  if (pos == program_.params.end()) {
    program_.params.push_back(e.name);
    program_.param_defaults.push_back(it->second);
    pos = program_.params.end() - 1;
  }
  out->param = static_cast<int>(pos - program_.params.begin());
  return out;
}

Node* ExprCompiler::walk_field(const ExprNode& e) {
  check_element(e.element);
  const int dim = ctx_.dims[static_cast<std::size_t>(e.element)];
  Node* out = node(e, field_type(dim, e.name, "an expression"));
  out->slot = program_.slot(dim, e.name);
  return out;
}

Node* ExprCompiler::walk_present(const ExprNode& e) {
  check_element(e.element);
  const int dim = ctx_.dims[static_cast<std::size_t>(e.element)];
  Node* out = node(e, FieldType::boolean());
  if (!complex_.fields(dim).find(e.name)) {  // no such field: absent everywhere
    out->kind = ExprNode::Kind::constant;
    out->i = 0;
    out->uniform = true;
    return out;
  }
  out->slot = program_.slot(dim, e.name);
  return out;
}

Node* ExprCompiler::walk_cell(const ExprNode& e) {
  check_element(e.element);
  return node(e, FieldType::cell(ctx_.dims[static_cast<std::size_t>(e.element)]));
}

Node* ExprCompiler::walk_cell_field(const ExprNode& e) {
  const Node* ref = walk(e.args[0]);
  if (ref->type.kind() != FieldKind::cell)
    fail_type("self.(x)." + e.name + " needs a cell, and x is a " + ref->type.name());
  Node* out = node(e, field_type(ref->type.cell_dim(), e.name, "self.(...)"));
  out->slot = program_.slot(ref->type.cell_dim(), e.name);
  out->args = {ref};
  return out;
}

Node* ExprCompiler::walk_unary(const ExprNode& e) {
  const Node* a = walk(e.args[0]);
  FieldType t = a->type;
  switch (e.op) {
    case Op::neg:
    case Op::abs:
      if (!numeric(t))
        fail_type(std::string("unary ") + (e.op == Op::neg ? "-" : "abs") + " of a " + t.name());
      break;
    case Op::logical_not:
      if (t != FieldType::boolean()) fail_type("not of a " + t.name() + " (needs a bool)");
      break;
    case Op::sqrt:
    case Op::to_float:
    case Op::cos:
    case Op::sin:
    case Op::exp:
    case Op::log:
      if (!numeric(t)) fail_type("sqrt/float of a " + t.name());
      t = FieldType::float64();
      break;
    default:
      fail("not a unary operator");
  }
  Node* out = node(e, t);
  out->args = {a};
  return out;
}

Node* ExprCompiler::walk_binary(const ExprNode& e) {
  const Node* a = walk(e.args[0]);
  const Node* b = walk(e.args[1]);
  const FieldType ta = a->type, tb = b->type;
  FieldType t = FieldType::boolean();
  switch (e.op) {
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
      // Cells order by id: what a seq's left-to-right order is made of.
      if (!(numeric(ta) && numeric(tb)) && !(ta == tb && ta.kind() == FieldKind::cell))
        fail_type("ordering a " + ta.name() + " and a " + tb.name());
      break;
    case Op::logical_and:
    case Op::logical_or:
      if (ta != FieldType::boolean() || tb != FieldType::boolean())
        fail_type("logic on a " + ta.name() + " and a " + tb.name() + " (needs bools)");
      break;
    default:
      fail("not a binary operator");
  }
  Node* out = node(e, t);
  out->args = {a, b};
  return out;
}

Node* ExprCompiler::walk_select(const ExprNode& e) {
  const Node* c = walk(e.args[0]);
  const Node* x = walk(e.args[1]);
  const Node* y = walk(e.args[2]);
  if (c->type != FieldType::boolean())
    fail_type("the condition of an if is a " + c->type.name() + ", not a bool");
  FieldType t = x->type;
  if (numeric(x->type) && numeric(y->type)) {
    if (x->type != y->type) t = FieldType::float64();
  } else if (x->type != y->type) {
    fail_type("the branches of an if are a " + x->type.name() + " and a " + y->type.name());
  }
  Node* out = node(e, t);
  out->args = {c, x, y};
  return out;
}

int ExprCompiler::fold_item_dim(const ExprNode& e, const char*& kind) const {
  const int D = complex_.dimension();
  const int n = ctx_.dims[static_cast<std::size_t>(e.element)];
  int item_dim = n;
  kind = "neighborsfold";
  if (e.over == FoldOver::faces) {
    item_dim = n - 1;
    kind = "facesfold";
  } else if (e.over == FoldOver::cofaces) {
    item_dim = n + 1;
    kind = "cofacesfold";
  } else if (e.over == FoldOver::incident) {
    item_dim = e.dim;
    kind = "incidentfold";
    if (item_dim == n)
      fail("incidentfold over the " + std::to_string(n) + "-cells of a " + std::to_string(n) + "-cell");
  }
  if (item_dim < 0 || item_dim > D)
    fail(std::string(kind) + " over " + std::to_string(n) + "-cells visits " + std::to_string(item_dim) +
         "-cells, and a " + std::to_string(D) + "-complex has none");
  if (!frames_.empty()) fail(std::string(kind) + " inside the step of another fold is not supported");
  if (e.over == FoldOver::neighbors && ctx_.p < 0)
    fail(
        "neighborsfold needs a neighbourhood p, which a patch does not have (use facesfold or "
        "cofacesfold)");
  return item_dim;
}

Node* ExprCompiler::walk_fold(const ExprNode& e) {
  check_element(e.element);
  const char* kind = nullptr;
  const int item_dim = fold_item_dim(e, kind);
  const int n = ctx_.dims[static_cast<std::size_t>(e.element)];
  const std::size_t k = e.names.size();
  Frame frame{item_dim, e.names, {}};
  std::vector<const Node*> init;
  for (std::size_t a = 0; a < k; ++a) {
    init.push_back(walk(e.args[a]));
    frame.types.push_back(init.back()->type);
  }
  frames_.push_back(frame);
  std::vector<const Node*> step;
  for (std::size_t a = 0; a < k; ++a) {
    step.push_back(walk(e.args[k + a]));
    const FieldType si = step.back()->type, ii = frame.types[a];
    // An accumulator keeps the type of its initial value; an int64 step of a
    // float64 accumulator is converted.
    const bool promoted = ii == FieldType::float64() && si == FieldType::int64();
    if (!(si == ii) && !promoted)
      fail_type(std::string(kind) + ": accumulator '" + e.names[a] + "' starts as a " + ii.name() +
                " and steps to a " + si.name() +
                (ii == FieldType::int64() && si == FieldType::float64() ? " (start it at 0.0)" : ""));
  }
  frames_.pop_back();
  Node* out = node(e, FieldType::boolean());
  out->item_dim = item_dim;
  out->element_dim = n;
  out->p = ctx_.p;
  out->init = init;
  out->step = step;
  for (std::size_t a = 0; a < k; ++a) out->acc_store.push_back(store_of(frame.types[a]));
  flatten(out);
  folds_[out] = frame;
  return out;
}

Node* ExprCompiler::walk_fold_result(const ExprNode& e) {
  const Node* f = walk(e.args[0]);
  const Frame& frame = folds_.at(f);
  auto pos = std::find(frame.names.begin(), frame.names.end(), e.name);
  if (pos == frame.names.end()) fail("the fold has no accumulator '" + e.name + "'");
  const auto a = static_cast<std::size_t>(pos - frame.names.begin());
  Node* out = node(e, frame.types[a]);
  out->acc = static_cast<int>(a);
  out->args = {f};
  return out;
}

Node* ExprCompiler::walk_accumulator(const ExprNode& e) {
  if (frames_.empty()) fail("acc." + e.name + " outside a fold");
  const Frame& frame = frames_.back();
  auto pos = std::find(frame.names.begin(), frame.names.end(), e.name);
  if (pos == frame.names.end()) fail("the fold has no accumulator '" + e.name + "'");
  const auto a = static_cast<std::size_t>(pos - frame.names.begin());
  Node* out = node(e, frame.types[a]);
  out->acc = static_cast<int>(a);
  out->in_frame = true;
  return out;
}

Node* ExprCompiler::walk_item_field(const ExprNode& e) {
  if (frames_.empty()) fail("item." + e.name + " outside a fold");
  const int dim = frames_.back().item_dim;
  Node* out = node(e, field_type(dim, e.name, "a fold"));
  out->slot = program_.slot(dim, e.name);
  out->in_frame = true;
  return out;
}

Node* ExprCompiler::walk_item_cell(const ExprNode& e) {
  if (frames_.empty()) fail("the item of a fold, outside a fold");
  Node* out = node(e, FieldType::cell(frames_.back().item_dim));
  out->in_frame = true;
  return out;
}

Node* ExprCompiler::derived(ExprNode::Kind kind, Op op, FieldType type, std::vector<const Node*> args) {
  ExprNode e;
  e.kind = kind;
  e.op = op;
  Node* n = node(e, type);
  n->args = std::move(args);
  for (const Node* a : n->args) n->in_frame = n->in_frame || a->in_frame;
  return n;
}

bool ExprCompiler::reads_element(const Node* n) {
  if (n->kind == ExprNode::Kind::field || n->kind == ExprNode::Kind::cell ||
      n->kind == ExprNode::Kind::present)
    return true;
  for (const Node* a : n->args)
    if (reads_element(a)) return true;
  return false;
}

bool ExprCompiler::reads_accumulator(const Node* n) {
  if (n->kind == ExprNode::Kind::accumulator) return true;
  for (const Node* a : n->args)
    if (reads_accumulator(a)) return true;
  return false;
}

std::optional<ExprCompiler::Flat> ExprCompiler::flat_step(const Node* s, int a) {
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
        if (is_acc(x) && !reads_accumulator(y))
          return Flat{Op::add, derived(K::unary, Op::neg, y->type, {y}), true};
        return std::nullopt;
      default:
        return std::nullopt;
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

void ExprCompiler::flatten(Node* fold) {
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

}  // namespace topocoll::rewrite::detail
