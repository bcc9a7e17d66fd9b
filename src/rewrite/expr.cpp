#include "topocoll/rewrite/expr.hpp"

#include <algorithm>
#include <sstream>

#include "core/check.hpp"

namespace topocoll::rewrite {

namespace {
ExprNode node(ExprNode::Kind kind) {
  ExprNode n;
  n.kind = kind;
  return n;
}
Expr make(ExprNode n) {
  for (const Expr& a : n.args) n.depth = std::max(n.depth, a->depth + 1);
  TC_REQUIRE(n.depth <= max_expr_depth, ValueError,
             "pattern expression: deeper than " << max_expr_depth << " levels");
  return std::make_shared<const ExprNode>(std::move(n));
}
void need(const Expr& e, const char* what) {
  TC_REQUIRE(e != nullptr, ValueError, "pattern expression: " << what << " is missing");
}
}  // namespace

Expr constant(Value value) {
  ExprNode n = node(ExprNode::Kind::constant);
  n.value = std::move(value);
  return make(std::move(n));
}

Expr symbol(std::string name) {
  TC_REQUIRE(!name.empty(), ValueError, "pattern expression: a symbol needs a name");
  ExprNode n = node(ExprNode::Kind::symbol);
  n.name = std::move(name);
  return make(std::move(n));
}

Expr parameter(std::string name) {
  ExprNode n = node(ExprNode::Kind::parameter);
  n.name = std::move(name);
  return make(std::move(n));
}

Expr field(int element, std::string name) {
  ExprNode n = node(ExprNode::Kind::field);
  n.element = element;
  n.name = std::move(name);
  return make(std::move(n));
}

Expr present(int element, std::string name) {
  ExprNode n = node(ExprNode::Kind::present);
  n.element = element;
  n.name = std::move(name);
  return make(std::move(n));
}

Expr cell(int element) {
  ExprNode n = node(ExprNode::Kind::cell);
  n.element = element;
  return make(std::move(n));
}

Expr cell_field(Expr reference, std::string name) {
  need(reference, "the cell of self.(...)");
  ExprNode n = node(ExprNode::Kind::cell_field);
  n.name = std::move(name);
  n.args = {std::move(reference)};
  return make(std::move(n));
}

Expr unary(Op op, Expr a) {
  need(a, "an operand");
  ExprNode n = node(ExprNode::Kind::unary);
  n.op = op;
  n.args = {std::move(a)};
  return make(std::move(n));
}

Expr binary(Op op, Expr a, Expr b) {
  need(a, "an operand");
  need(b, "an operand");
  ExprNode n = node(ExprNode::Kind::binary);
  n.op = op;
  n.args = {std::move(a), std::move(b)};
  return make(std::move(n));
}

Expr select(Expr condition, Expr if_true, Expr if_false) {
  need(condition, "a condition");
  need(if_true, "a value");
  need(if_false, "a value");
  ExprNode n = node(ExprNode::Kind::select);
  n.args = {std::move(condition), std::move(if_true), std::move(if_false)};
  return make(std::move(n));
}

Expr fold(FoldOver over, int element, std::vector<std::string> names, std::vector<Expr> initial,
          std::vector<Expr> step) {
  TC_REQUIRE(!names.empty() && names.size() == initial.size() && names.size() == step.size(), ValueError,
             "fold: " << names.size() << " accumulator fields, " << initial.size() << " initial values and "
                      << step.size() << " steps (they must match, and be at least one)");
  ExprNode n = node(ExprNode::Kind::fold);
  n.over = over;
  n.element = element;
  n.names = std::move(names);
  for (auto& e : initial) {
    need(e, "a fold's initial value");
    n.args.push_back(std::move(e));
  }
  for (auto& e : step) {
    need(e, "a fold's step");
    n.args.push_back(std::move(e));
  }
  return make(std::move(n));
}

Expr incident_fold(int element, int dim, std::vector<std::string> names, std::vector<Expr> initial,
                   std::vector<Expr> step) {
  Expr f = fold(FoldOver::incident, element, std::move(names), std::move(initial), std::move(step));
  auto n = std::make_shared<ExprNode>(*f);
  n->dim = dim;
  return n;
}

Expr fold_result(Expr f, std::string name) {
  need(f, "a fold");
  TC_REQUIRE(f->kind == ExprNode::Kind::fold, ValueError, "fold_result: not a fold");
  ExprNode n = node(ExprNode::Kind::fold_result);
  n.name = std::move(name);
  n.args = {std::move(f)};
  return make(std::move(n));
}

Expr accumulator(std::string name) {
  ExprNode n = node(ExprNode::Kind::accumulator);
  n.name = std::move(name);
  return make(std::move(n));
}

Expr item_field(std::string name) {
  ExprNode n = node(ExprNode::Kind::item_field);
  n.name = std::move(name);
  return make(std::move(n));
}

Expr item_cell() {
  return make(node(ExprNode::Kind::item_cell));
}

Expr operator+(Expr a, Expr b) {
  return binary(Op::add, std::move(a), std::move(b));
}
Expr operator-(Expr a, Expr b) {
  return binary(Op::sub, std::move(a), std::move(b));
}
Expr operator*(Expr a, Expr b) {
  return binary(Op::mul, std::move(a), std::move(b));
}
Expr operator/(Expr a, Expr b) {
  return binary(Op::div, std::move(a), std::move(b));
}
Expr operator-(Expr a) {
  return unary(Op::neg, std::move(a));
}
Expr operator+(Expr a, double b) {
  return std::move(a) + constant(b);
}
Expr operator-(Expr a, double b) {
  return std::move(a) - constant(b);
}
Expr operator*(Expr a, double b) {
  return std::move(a) * constant(b);
}
Expr operator/(Expr a, double b) {
  return std::move(a) / constant(b);
}
Expr operator+(double a, Expr b) {
  return constant(a) + std::move(b);
}
Expr operator-(double a, Expr b) {
  return constant(a) - std::move(b);
}
Expr operator*(double a, Expr b) {
  return constant(a) * std::move(b);
}
Expr operator/(double a, Expr b) {
  return constant(a) / std::move(b);
}
Expr eq(Expr a, Expr b) {
  return binary(Op::eq, std::move(a), std::move(b));
}
Expr ne(Expr a, Expr b) {
  return binary(Op::ne, std::move(a), std::move(b));
}
Expr lt(Expr a, Expr b) {
  return binary(Op::lt, std::move(a), std::move(b));
}
Expr le(Expr a, Expr b) {
  return binary(Op::le, std::move(a), std::move(b));
}
Expr gt(Expr a, Expr b) {
  return binary(Op::gt, std::move(a), std::move(b));
}
Expr ge(Expr a, Expr b) {
  return binary(Op::ge, std::move(a), std::move(b));
}
Expr all_of(Expr a, Expr b) {
  return binary(Op::logical_and, std::move(a), std::move(b));
}
Expr any_of(Expr a, Expr b) {
  return binary(Op::logical_or, std::move(a), std::move(b));
}
Expr negation(Expr a) {
  return unary(Op::logical_not, std::move(a));
}

namespace {
const char* op_text(Op op) {
  switch (op) {
    case Op::add:
      return "+";
    case Op::sub:
      return "-";
    case Op::mul:
      return "*";
    case Op::div:
      return "/";
    case Op::min:
      return "min";
    case Op::max:
      return "max";
    case Op::eq:
      return "==";
    case Op::ne:
      return "!=";
    case Op::lt:
      return "<";
    case Op::le:
      return "<=";
    case Op::gt:
      return ">";
    case Op::ge:
      return ">=";
    case Op::logical_and:
      return "&&";
    case Op::logical_or:
      return "||";
    case Op::neg:
      return "-";
    case Op::logical_not:
      return "!";
    case Op::sqrt:
      return "sqrt";
    case Op::abs:
      return "abs";
    case Op::to_float:
      return "float";
    case Op::cos:
      return "cos";
    case Op::sin:
      return "sin";
    case Op::exp:
      return "exp";
    case Op::log:
      return "log";
  }
  return "?";
}

bool leaf(const ExprNode& e) {
  switch (e.kind) {
    case ExprNode::Kind::constant:
    case ExprNode::Kind::symbol:
    case ExprNode::Kind::parameter:
    case ExprNode::Kind::field:
    case ExprNode::Kind::cell:
    case ExprNode::Kind::accumulator:
    case ExprNode::Kind::item_field:
    case ExprNode::Kind::item_cell:
    case ExprNode::Kind::present:
      return true;
    default:
      return false;
  }
}

void print_constant(const Value& value, std::ostream& out) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Symbol>)
          out << "'#" << v.id;
        else if constexpr (std::is_same_v<T, CellRef>) {
          if (v.id < 0)
            out << "none";
          else
            out << "cell" << v.dim << "(" << v.id << ")";
        } else if constexpr (std::is_same_v<T, std::vector<double>>)
          out << "vec" << v.size();
        else if constexpr (std::is_same_v<T, bool>)
          out << (v ? "true" : "false");
        else
          out << v;
      },
      value);
}

}  // namespace

void ExprPrinter::share(const Expr& e) {
  if (!e || leaf(*e)) return;
  if (++uses_[e.get()] > 1) return;  // its arguments are counted once
  for (const Expr& a : e->args) share(a);
}

std::string ExprPrinter::operator()(const Expr& e) {
  std::ostringstream out;
  render(e, out, false);
  return out.str();
}

void ExprPrinter::render(const Expr& e, std::ostream& out, bool top) {
  if (!e) {
    out << "<none>";
    return;
  }
  // A subexpression used more than once prints once, as a let binding.
  if (!top && !leaf(*e) && e->kind != ExprNode::Kind::fold && e->kind != ExprNode::Kind::fold_result) {
    auto it = uses_.find(e.get());
    if (it != uses_.end() && it->second > 1) {
      out << let_name(e);
      return;
    }
  }
  auto arg = [&](std::size_t i) { render(e->args[i], out, false); };
  switch (e->kind) {
    case ExprNode::Kind::constant:
      print_constant(e->value, out);
      break;
    case ExprNode::Kind::symbol:
      out << "'" << e->name;
      break;
    case ExprNode::Kind::parameter:
      out << e->name;
      break;
    case ExprNode::Kind::field:
      out << element_name(e->element) << "." << e->name;
      break;
    case ExprNode::Kind::cell:
      out << element_name(e->element);
      break;
    case ExprNode::Kind::cell_field:
      out << "self.(";
      arg(0);
      out << ")." << e->name;
      break;
    case ExprNode::Kind::unary:
      out << op_text(e->op) << "(";
      arg(0);
      out << ")";
      break;
    case ExprNode::Kind::binary:
      render_binary(*e, out);
      break;
    case ExprNode::Kind::select:
      out << "(if ";
      arg(0);
      out << " then ";
      arg(1);
      out << " else ";
      arg(2);
      out << ")";
      break;
    case ExprNode::Kind::fold:
      render_fold(*e, out);
      break;
    case ExprNode::Kind::fold_result:
      // A fold read for several fields prints once.
      out << let_name(e->args[0]) << "." << e->name;
      break;
    case ExprNode::Kind::accumulator:
      out << "acc." << e->name;
      break;
    case ExprNode::Kind::item_field:
      out << "item." << e->name;
      break;
    case ExprNode::Kind::item_cell:
      out << "item";
      break;
    case ExprNode::Kind::present:
      out << "present(" << element_name(e->element) << "." << e->name << ")";
      break;
  }
}

const std::string& ExprPrinter::let_name(const Expr& e) {
  auto named = let_names_.find(e.get());
  if (named == let_names_.end()) {
    std::ostringstream body;
    render(e, body, true);
    const std::string name = "t" + std::to_string(lets_.size() + 1);
    lets_.emplace_back(name, body.str());
    named = let_names_.emplace(e.get(), name).first;
  }
  return named->second;
}

std::string ExprPrinter::element_name(int k) const {
  const auto u = static_cast<std::size_t>(k);
  return k >= 0 && u < names_.size() && !names_[u].empty() ? names_[u] : "$" + std::to_string(k);
}

void ExprPrinter::render_binary(const ExprNode& e, std::ostream& out) {
  if (e.op == Op::min || e.op == Op::max) {
    out << op_text(e.op) << "(";
    render(e.args[0], out, false);
    out << ", ";
    render(e.args[1], out, false);
    out << ")";
  } else {
    out << "(";
    render(e.args[0], out, false);
    out << " " << op_text(e.op) << " ";
    render(e.args[1], out, false);
    out << ")";
  }
}

void ExprPrinter::render_fold(const ExprNode& e, std::ostream& out) {
  const char* over = e.over == FoldOver::neighbors ? "neighborsfold"
                     : e.over == FoldOver::faces   ? "facesfold"
                     : e.over == FoldOver::cofaces ? "cofacesfold"
                                                   : "incidentfold";
  out << over << "(" << element_name(e.element) << ", {";
  const std::size_t k = e.names.size();
  for (std::size_t i = 0; i < k; ++i) {
    out << (i ? ", " : "") << e.names[i] << " = ";
    render(e.args[i], out, false);
    out << " -> ";
    render(e.args[k + i], out, false);
  }
  out << "})";
}

std::string to_string(const Expr& e, std::span<const std::string> element_names) {
  ExprPrinter printer(element_names);
  printer.share(e);
  const std::string body = printer(e);
  std::string out;
  for (const auto& [name, value] : printer.lets()) out += "let " + name + " = " + value + " in ";
  return out + body;
}

}  // namespace topocoll::rewrite
