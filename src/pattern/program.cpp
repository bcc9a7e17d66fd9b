#include "pattern/program.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/check.hpp"

namespace topocoll::pattern::detail {

Evaluator::Evaluator(const Binding& binding, std::size_t rows, std::span<const Index* const> cells)
    : b_(binding), rows_(rows), cells_(cells) {
  ok.assign(rows, 1);
}

Evaluator::Evaluator(const Evaluator& parent, Frame* frame)
    : b_(parent.b_), rows_(parent.rows_), cells_(parent.cells_), parent_(&parent), frame_(frame) {}

namespace {

void resize(Reg& r, Store store, std::size_t rows) {
  r.store = store;
  if (store == Store::f64) r.f.resize(rows);
  else r.i.resize(rows);
}

/// Reads one stored value of a column as the evaluator holds it.
template <class Out> void load_column(const Column& col, Store store, const Index* cells, std::size_t rows,
                                      const std::int64_t* refs, Out& out, std::uint8_t* ok, bool check) {
  const FieldKind kind = col.type().kind();
  const std::byte* base = col.bytes();
  auto at = [&](std::size_t r) -> std::int64_t { return cells ? cells[r] : refs[r]; };
  for (std::size_t r = 0; r < rows; ++r) {
    const std::int64_t c = at(r);
    if (c < 0 || static_cast<std::size_t>(c) >= col.rows()) {
      if (store == Store::f64) out.f[r] = 0.0;
      else out.i[r] = 0;
      if (check && ok) ok[r] = 0;
      continue;
    }
    const auto row = static_cast<std::size_t>(c);
    switch (kind) {
      case FieldKind::float64: {
        double v;
        std::memcpy(&v, base + row * 8, 8);
        if (store == Store::f64) out.f[r] = v;
        else out.i[r] = static_cast<std::int64_t>(v);
        break;
      }
      case FieldKind::int64:
      case FieldKind::cell: {
        std::int64_t v;
        std::memcpy(&v, base + row * 8, 8);
        if (store == Store::i64) out.i[r] = v;
        else out.f[r] = static_cast<double>(v);
        break;
      }
      case FieldKind::boolean: out.i[r] = std::to_integer<std::int64_t>(base[row]); break;
      case FieldKind::symbol: {
        std::int32_t v;
        std::memcpy(&v, base + row * 4, 4);
        out.i[r] = v;
        break;
      }
      case FieldKind::vector: break;  // rejected by the compiler
    }
    if (ok && !col.present(row)) ok[r] = 0;
  }
}

}  // namespace

const Reg& Evaluator::eval(const Node* node) {
  if (parent_ && !node->in_frame) return const_cast<Evaluator*>(parent_)->eval(node);
  auto it = memo_.find(node);
  if (it != memo_.end()) return it->second;
  Reg& out = memo_[node];
  compute(node, out);
  return out;
}

void Evaluator::compute(const Node* node, Reg& out) {
  // Presence failures land in the root evaluator's `ok`.
  std::uint8_t* okp = nullptr;
  for (const Evaluator* e = this; e; e = e->parent_)
    if (!e->parent_) okp = const_cast<Evaluator*>(e)->ok.data();
  const std::size_t n = rows_;
  resize(out, node->store, n);
  using K = ExprNode::Kind;
  switch (node->kind) {
    case K::symbol:
      std::fill(out.i.begin(), out.i.end(), b_.symbol_ids[static_cast<std::size_t>(node->slot)]);
      return;
    case K::constant:
      if (node->store == Store::f64) std::fill(out.f.begin(), out.f.end(), node->f);
      else std::fill(out.i.begin(), out.i.end(), node->i);
      return;
    case K::parameter:
      if (node->store == Store::f64) std::fill(out.f.begin(), out.f.end(), b_.param_f[static_cast<std::size_t>(node->param)]);
      else std::fill(out.i.begin(), out.i.end(), b_.param_i[static_cast<std::size_t>(node->param)]);
      return;
    case K::field:
      load_column(*b_.columns[static_cast<std::size_t>(node->slot)], node->store,
                  cells_[static_cast<std::size_t>(node->element)], n, nullptr, out, okp, true);
      return;
    case K::cell: {
      const Index* c = cells_[static_cast<std::size_t>(node->element)];
      for (std::size_t r = 0; r < n; ++r) out.i[r] = c[r];
      return;
    }
    case K::cell_field: {
      const Reg& ref = eval(node->args[0]);
      load_column(*b_.columns[static_cast<std::size_t>(node->slot)], node->store, nullptr, n, ref.i.data(), out, okp, true);
      return;
    }
    case K::item_field:
      // Rows with no visited cell read 0; their accumulator is not updated anyway.
      load_column(*b_.columns[static_cast<std::size_t>(node->slot)], node->store, nullptr, n, frame_->item.data(), out,
                  nullptr, false);
      for (std::size_t r = 0; r < n; ++r)
        if (frame_->item[r] >= 0 && !b_.columns[static_cast<std::size_t>(node->slot)]->present(static_cast<std::size_t>(frame_->item[r])))
          okp[r] = 0;
      return;
    case K::item_cell: out.i = frame_->item; return;
    case K::accumulator: out = frame_->acc[static_cast<std::size_t>(node->acc)]; return;
    case K::fold: fold(node, out); return;
    case K::fold_result: {
      eval(node->args[0]);
      const Evaluator* owner = this;
      while (owner && !owner->folds_.count(node->args[0])) owner = owner->parent_;
      out = owner->folds_.at(node->args[0])[static_cast<std::size_t>(node->acc)];
      return;
    }
    case K::unary: {
      const Reg& a = eval(node->args[0]);
      switch (node->op) {
        case Op::neg:
          if (node->store == Store::f64)
            for (std::size_t r = 0; r < n; ++r) out.f[r] = -a.as_f(r);
          else
            for (std::size_t r = 0; r < n; ++r) out.i[r] = -a.i[r];
          return;
        case Op::logical_not:
          for (std::size_t r = 0; r < n; ++r) out.i[r] = a.i[r] == 0;
          return;
        case Op::sqrt:
          for (std::size_t r = 0; r < n; ++r) out.f[r] = std::sqrt(a.as_f(r));
          return;
        case Op::abs:
          if (node->store == Store::f64)
            for (std::size_t r = 0; r < n; ++r) out.f[r] = std::abs(a.as_f(r));
          else
            for (std::size_t r = 0; r < n; ++r) out.i[r] = std::abs(a.i[r]);
          return;
        case Op::to_float:
          for (std::size_t r = 0; r < n; ++r) out.f[r] = a.as_f(r);
          return;
        default: return;
      }
    }
    case K::binary: {
      const Reg& a = eval(node->args[0]);
      const Reg& b = eval(node->args[1]);
      const bool real = a.store == Store::f64 || b.store == Store::f64;
      auto arith = [&](auto fn) {
        if (node->store == Store::f64)
          for (std::size_t r = 0; r < n; ++r) out.f[r] = fn(a.as_f(r), b.as_f(r));
        else
          for (std::size_t r = 0; r < n; ++r) out.i[r] = fn(a.i[r], b.i[r]);
      };
      auto compare = [&](auto fn) {
        if (real)
          for (std::size_t r = 0; r < n; ++r) out.i[r] = fn(a.as_f(r), b.as_f(r)) ? 1 : 0;
        else
          for (std::size_t r = 0; r < n; ++r) out.i[r] = fn(a.i[r], b.i[r]) ? 1 : 0;
      };
      switch (node->op) {
        case Op::add: arith([](auto x, auto y) { return x + y; }); return;
        case Op::sub: arith([](auto x, auto y) { return x - y; }); return;
        case Op::mul: arith([](auto x, auto y) { return x * y; }); return;
        case Op::div:
          for (std::size_t r = 0; r < n; ++r) out.f[r] = a.as_f(r) / b.as_f(r);
          return;
        case Op::min: arith([](auto x, auto y) { return y < x ? y : x; }); return;
        case Op::max: arith([](auto x, auto y) { return x < y ? y : x; }); return;
        case Op::eq: compare([](auto x, auto y) { return x == y; }); return;
        case Op::ne: compare([](auto x, auto y) { return x != y; }); return;
        case Op::lt: compare([](auto x, auto y) { return x < y; }); return;
        case Op::le: compare([](auto x, auto y) { return x <= y; }); return;
        case Op::gt: compare([](auto x, auto y) { return x > y; }); return;
        case Op::ge: compare([](auto x, auto y) { return x >= y; }); return;
        case Op::logical_and:
          for (std::size_t r = 0; r < n; ++r) out.i[r] = (a.i[r] != 0) && (b.i[r] != 0);
          return;
        case Op::logical_or:
          for (std::size_t r = 0; r < n; ++r) out.i[r] = (a.i[r] != 0) || (b.i[r] != 0);
          return;
        default: return;
      }
    }
    case K::select: {
      const Reg& c = eval(node->args[0]);
      const Reg& x = eval(node->args[1]);
      const Reg& y = eval(node->args[2]);
      if (node->store == Store::f64)
        for (std::size_t r = 0; r < n; ++r) out.f[r] = c.i[r] ? x.as_f(r) : y.as_f(r);
      else
        for (std::size_t r = 0; r < n; ++r) out.i[r] = c.i[r] ? x.i[r] : y.i[r];
      return;
    }
  }
}

void Evaluator::fold(const Node* node, Reg&) {
  const std::size_t k = node->init.size();
  std::vector<Reg> acc(k);
  for (std::size_t a = 0; a < k; ++a) {
    const Reg& init = eval(node->init[a]);
    const Store store = node->step[a]->store == Store::f64 || init.store == Store::f64 ? Store::f64 : Store::i64;
    resize(acc[a], store, rows_);
    for (std::size_t r = 0; r < rows_; ++r) {
      if (store == Store::f64) acc[a].f[r] = init.as_f(r);
      else acc[a].i[r] = init.i[r];
    }
  }
  const View& view = *b_.view;
  const Csr& incident = node->over == FoldOver::neighbors ? view.neighbors(b_.n, b_.p)
                        : node->over == FoldOver::faces   ? view.incident(b_.n, b_.n - 1)
                                                          : view.incident(b_.n, b_.n + 1);
  const Index* cells = cells_[static_cast<std::size_t>(node->element)];
  std::size_t longest = 0;
  for (std::size_t r = 0; r < rows_; ++r) longest = std::max(longest, incident.row_size(static_cast<std::size_t>(cells[r])));
  Frame frame;
  frame.item_dim = node->item_dim;
  frame.item.resize(rows_);
  std::vector<Reg> next(k);
  for (std::size_t slot = 0; slot < longest; ++slot) {
    for (std::size_t r = 0; r < rows_; ++r) {
      auto row = incident.row(static_cast<std::size_t>(cells[r]));
      frame.item[r] = slot < row.size() ? row[slot] : -1;
    }
    frame.acc = acc;
    Evaluator child(*this, &frame);
    // Every accumulator field steps from the previous values at once.
    for (std::size_t a = 0; a < k; ++a) next[a] = child.eval(node->step[a]);
    for (std::size_t a = 0; a < k; ++a)
      for (std::size_t r = 0; r < rows_; ++r) {
        if (frame.item[r] < 0) continue;
        if (acc[a].store == Store::f64) acc[a].f[r] = next[a].as_f(r);
        else acc[a].i[r] = next[a].i[r];
      }
  }
  folds_[node] = std::move(acc);
}

}  // namespace topocoll::pattern::detail
