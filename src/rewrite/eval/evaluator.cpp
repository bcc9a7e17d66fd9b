#include "rewrite/eval/evaluator.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "core/scratch.hpp"

namespace topocoll::rewrite::detail {

Evaluator::Evaluator(const Binding& binding) : Evaluator(binding, nullptr) {}

Evaluator::Evaluator(const Binding& binding, Evaluator* parent)
    : b_(binding),
      parent_(parent),
      regs_(binding.nodes),
      stamp_(binding.nodes, 0),
      fold_acc_(binding.nodes) {}

Evaluator::~Evaluator() = default;

void Evaluator::reset(std::size_t rows, std::span<const Index* const> cells) {
  rows_ = rows;
  cells_.assign(cells.begin(), cells.end());
  ok.assign(rows, 1);
  if (++generation_ == 0) {  // wrapped: forget every stamp
    std::fill(stamp_.begin(), stamp_.end(), 0);
    generation_ = 1;
  }
}

std::uint8_t* Evaluator::root_ok() {
  Evaluator* e = this;
  while (e->parent_) e = e->parent_;
  return e->ok.data();
}

namespace {

void resize(Reg& r, Store store, std::size_t rows) {
  r.store = store;
  if (store == Store::f64)
    r.f.resize(rows);
  else
    r.i.resize(rows);
}

/// Loads the rows `at(r)` of a column as the evaluator holds them; rows out of range
/// (no cell) read 0, and absent values clear ok[r] (when ok is given).
template <class At>
void load_column(const Column& col, Store store, std::size_t rows, At at, Reg& out, std::uint8_t* ok,
                 bool out_of_range_fails) {
  const std::byte* base = col.bytes();
  const auto limit = static_cast<std::int64_t>(col.rows());
  auto each = [&](auto read) {
    if (store == Store::f64) {
      double* o = out.f.data();
      for (std::size_t r = 0; r < rows; ++r) {
        const std::int64_t c = at(r);
        o[r] = c >= 0 && c < limit ? static_cast<double>(read(static_cast<std::size_t>(c))) : 0.0;
      }
    } else {
      std::int64_t* o = out.i.data();
      for (std::size_t r = 0; r < rows; ++r) {
        const std::int64_t c = at(r);
        o[r] = c >= 0 && c < limit ? static_cast<std::int64_t>(read(static_cast<std::size_t>(c))) : 0;
      }
    }
  };
  switch (col.type().kind()) {
    case FieldKind::float64: {
      const auto* v = reinterpret_cast<const double*>(base);
      if (store == Store::f64)
        each([v](std::size_t c) { return v[c]; });
      else
        each([v](std::size_t c) { return static_cast<std::int64_t>(v[c]); });
      break;
    }
    case FieldKind::int64:
    case FieldKind::cell: {
      const auto* v = reinterpret_cast<const std::int64_t*>(base);
      each([v](std::size_t c) { return v[c]; });
      break;
    }
    case FieldKind::boolean: {
      const auto* v = reinterpret_cast<const std::uint8_t*>(base);
      each([v](std::size_t c) { return static_cast<std::int64_t>(v[c]); });
      break;
    }
    case FieldKind::symbol: {
      const auto* v = reinterpret_cast<const std::int32_t*>(base);
      each([v](std::size_t c) { return static_cast<std::int64_t>(v[c]); });
      break;
    }
    case FieldKind::vector:
      break;  // rejected by the compiler
  }
  if (!ok) return;
  const bool check_presence = !col.all_present();
  if (!check_presence && !out_of_range_fails) return;
  for (std::size_t r = 0; r < rows; ++r) {
    const std::int64_t c = at(r);
    if (c < 0 || c >= limit) {
      if (out_of_range_fails) ok[r] = 0;
    } else if (check_presence && !col.present(static_cast<std::size_t>(c))) {
      ok[r] = 0;
    }
  }
}

/// Loads a column at valid cell ids (matched or visited cells): no range checks,
/// and a straight conversion when the ids are consecutive (a scan).
void load_cells(const Column& col, Store store, const Index* cells, std::size_t rows, Reg& out,
                std::uint8_t* ok) {
  if (rows == 0) return;
  const bool consecutive =
      cells[rows - 1] - cells[0] == static_cast<Index>(rows - 1) &&
      std::adjacent_find(cells, cells + rows, [](Index x, Index y) { return y != x + 1; }) == cells + rows;
  const std::byte* base = col.bytes();
  auto each = [&](const auto* v) {
    if (consecutive) v += cells[0];
    if (store == Store::f64) {
      double* o = out.f.data();
      if (consecutive)
        for (std::size_t r = 0; r < rows; ++r) o[r] = static_cast<double>(v[r]);
      else
        for (std::size_t r = 0; r < rows; ++r) o[r] = static_cast<double>(v[cells[r]]);
    } else {
      std::int64_t* o = out.i.data();
      if (consecutive)
        for (std::size_t r = 0; r < rows; ++r) o[r] = static_cast<std::int64_t>(v[r]);
      else
        for (std::size_t r = 0; r < rows; ++r) o[r] = static_cast<std::int64_t>(v[cells[r]]);
    }
  };
  switch (col.type().kind()) {
    case FieldKind::float64:
      each(reinterpret_cast<const double*>(base));
      break;
    case FieldKind::int64:
    case FieldKind::cell:
      each(reinterpret_cast<const std::int64_t*>(base));
      break;
    case FieldKind::boolean:
      each(reinterpret_cast<const std::uint8_t*>(base));
      break;
    case FieldKind::symbol:
      each(reinterpret_cast<const std::int32_t*>(base));
      break;
    case FieldKind::vector:
      break;  // rejected by the compiler
  }
  if (!ok || col.all_present()) return;
  for (std::size_t r = 0; r < rows; ++r)
    if (!col.present(static_cast<std::size_t>(cells[r]))) ok[r] = 0;
}

template <class T>
T apply_op(Op op, T x, T y) {
  switch (op) {
    case Op::add:
      return x + y;
    case Op::sub:
      return x - y;
    case Op::mul:
      return x * y;
    case Op::min:
      return y < x ? y : x;
    case Op::max:
      return x < y ? y : x;
    case Op::logical_and:
      return (x != 0) && (y != 0);
    case Op::logical_or:
      return (x != 0) || (y != 0);
    default:
      return x;
  }
}

}  // namespace

const Reg& Evaluator::eval(const Node* node) {
  if (parent_ && !node->in_frame) return parent_->eval(node);
  const auto id = static_cast<std::size_t>(node->id);
  if (node->kind == ExprNode::Kind::fold_result) {
    // The accumulator itself, when it is stored as the result is typed.
    const Node* f = node->args[0];
    eval(f);
    const Reg& a = fold_acc_[static_cast<std::size_t>(f->id)][static_cast<std::size_t>(node->acc)];
    if (a.store == node->store) return a;
  }
  Reg& out = regs_[id];
  if (stamp_[id] == generation_) return out;
  // Constants and parameters stay filled across batches (one binding per evaluator).
  if (node->uniform && stamp_[id] != 0 && (out.store == Store::f64 ? out.f.size() : out.i.size()) >= rows_) {
    stamp_[id] = generation_;
    return out;
  }
  compute(node, out);
  stamp_[id] = generation_;
  return out;
}

// The common case of a cell field (the coordinates of an edge's end), without
// branches: an id out of range (no cell) reads row 0, yields 0 and fails the row. The
// float fields read through the same reference are gathered in the same pass.
inline void Evaluator::gather_float_fields(const Node* node, const std::int64_t* ref, const Column& col,
                                           Reg& out, std::uint8_t* okp) {
  const std::size_t n = rows_;
  const auto limit = static_cast<std::uint64_t>(col.rows());
  std::array<const double*, 8> from{};
  std::array<double*, 8> to{};
  std::array<const Column*, 8> cols{};
  std::size_t k = 0;
  for (const Node* s : node->gather_group.empty() ? std::vector<const Node*>{node} : node->gather_group) {
    if (k == from.size()) break;
    const auto sid = static_cast<std::size_t>(s->id);
    if (s != node && stamp_[sid] == generation_) continue;
    const Column& sc = *b_.columns[static_cast<std::size_t>(s->slot)];
    Reg& so = s == node ? out : regs_[sid];
    if (s != node) resize(so, Store::f64, n);
    from[k] = reinterpret_cast<const double*>(sc.bytes());
    to[k] = so.f.data();
    cols[k] = &sc;
    ++k;
    if (s != node) stamp_[sid] = generation_;
  }
  bool all_in = true;
  for (std::size_t r = 0; r < n; ++r) {
    const bool in = static_cast<std::uint64_t>(ref[r]) < limit;
    all_in = all_in && in;
    const std::int64_t at = in ? ref[r] : 0;
    for (std::size_t j = 0; j < k; ++j) to[j][r] = in ? from[j][at] : 0.0;
  }
  bool all_present = true;
  for (std::size_t j = 0; j < k; ++j) all_present = all_present && cols[j]->all_present();
  if (all_in && all_present) return;
  for (std::size_t r = 0; r < n; ++r) {
    const auto at = static_cast<std::uint64_t>(ref[r]);
    bool good = at < limit;
    for (std::size_t j = 0; j < k && good; ++j) good = cols[j]->present(static_cast<std::size_t>(at));
    if (!good) okp[r] = 0;
  }
}

inline void Evaluator::compute_cell_field(const Node* node, Reg& out, std::uint8_t* okp) {
  const std::int64_t* ref = eval(node->args[0]).i.data();
  const Column& col = *b_.columns[static_cast<std::size_t>(node->slot)];
  if (col.type() == FieldType::float64() && node->store == Store::f64) {
    gather_float_fields(node, ref, col, out, okp);
    return;
  }
  load_column(col, node->store, rows_, [ref](std::size_t r) { return ref[r]; }, out, okp, true);
}

inline void Evaluator::compute_item_field(const Node* node, Reg& out, std::uint8_t* okp) {
  if (!parent_) {  // flat terms: every row visits a cell
    load_cells(*b_.columns[static_cast<std::size_t>(node->slot)], node->store, frame_.item, rows_, out, okp);
    return;
  }
  // A row with no visited cell (wavefront) reads 0; its accumulator is not updated.
  const Index* item = frame_.item;
  load_column(
      *b_.columns[static_cast<std::size_t>(node->slot)], node->store, rows_,
      [item](std::size_t r) { return static_cast<std::int64_t>(item[r]); }, out, okp, false);
}

inline void Evaluator::copy_accumulator(const Node* node, const Reg& a, Reg& out) const {
  const std::size_t n = rows_;
  if (node->store == Store::f64)
    for (std::size_t r = 0; r < n; ++r) out.f[r] = a.as_f(r);
  else
    std::copy(a.i.begin(), a.i.begin() + static_cast<std::ptrdiff_t>(n), out.i.begin());
}

inline void Evaluator::compute_unary(const Node* node, Reg& out) {
  const std::size_t n = rows_;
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
    case Op::cos:
      for (std::size_t r = 0; r < n; ++r) out.f[r] = std::cos(a.as_f(r));
      return;
    case Op::sin:
      for (std::size_t r = 0; r < n; ++r) out.f[r] = std::sin(a.as_f(r));
      return;
    case Op::exp:
      for (std::size_t r = 0; r < n; ++r) out.f[r] = std::exp(a.as_f(r));
      return;
    case Op::log:
      for (std::size_t r = 0; r < n; ++r) out.f[r] = std::log(a.as_f(r));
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
    default:
      return;
  }
}

inline void Evaluator::compute_binary(const Node* node, Reg& out) {
  const std::size_t n = rows_;
  const Reg& a = eval(node->args[0]);
  const Reg& b = eval(node->args[1]);
  const bool real = a.store == Store::f64 || b.store == Store::f64;
  // The common cases read the operands directly, so the loops vectorise.
  auto arith = [&](auto fn) {
    if (node->store == Store::f64) {
      double* o = out.f.data();
      if (a.store == Store::f64 && b.store == Store::f64) {
        const double *x = a.f.data(), *y = b.f.data();
        for (std::size_t r = 0; r < n; ++r) o[r] = fn(x[r], y[r]);
      } else {
        for (std::size_t r = 0; r < n; ++r) o[r] = fn(a.as_f(r), b.as_f(r));
      }
    } else {
      std::int64_t* o = out.i.data();
      const std::int64_t *x = a.i.data(), *y = b.i.data();
      for (std::size_t r = 0; r < n; ++r) o[r] = fn(x[r], y[r]);
    }
  };
  auto compare = [&](auto fn) {
    std::int64_t* o = out.i.data();
    if (real) {
      for (std::size_t r = 0; r < n; ++r) o[r] = fn(a.as_f(r), b.as_f(r)) ? 1 : 0;
    } else {
      const std::int64_t *x = a.i.data(), *y = b.i.data();
      for (std::size_t r = 0; r < n; ++r) o[r] = fn(x[r], y[r]) ? 1 : 0;
    }
  };
  switch (node->op) {
    case Op::add:
      arith([](auto x, auto y) { return x + y; });
      return;
    case Op::sub:
      arith([](auto x, auto y) { return x - y; });
      return;
    case Op::mul:
      arith([](auto x, auto y) { return x * y; });
      return;
    case Op::div:
      if (a.store == Store::f64 && b.store == Store::f64)
        for (std::size_t r = 0; r < n; ++r) out.f[r] = a.f[r] / b.f[r];
      else
        for (std::size_t r = 0; r < n; ++r) out.f[r] = a.as_f(r) / b.as_f(r);
      return;
    case Op::min:
      arith([](auto x, auto y) { return y < x ? y : x; });
      return;
    case Op::max:
      arith([](auto x, auto y) { return x < y ? y : x; });
      return;
    case Op::eq:
      compare([](auto x, auto y) { return x == y; });
      return;
    case Op::ne:
      compare([](auto x, auto y) { return x != y; });
      return;
    case Op::lt:
      compare([](auto x, auto y) { return x < y; });
      return;
    case Op::le:
      compare([](auto x, auto y) { return x <= y; });
      return;
    case Op::gt:
      compare([](auto x, auto y) { return x > y; });
      return;
    case Op::ge:
      compare([](auto x, auto y) { return x >= y; });
      return;
    case Op::logical_and: {
      const std::int64_t *x = a.i.data(), *y = b.i.data();
      for (std::size_t r = 0; r < n; ++r) out.i[r] = (x[r] != 0) & (y[r] != 0);
      return;
    }
    case Op::logical_or: {
      const std::int64_t *x = a.i.data(), *y = b.i.data();
      for (std::size_t r = 0; r < n; ++r) out.i[r] = (x[r] != 0) | (y[r] != 0);
      return;
    }
    default:
      return;
  }
}

inline void Evaluator::compute_select(const Node* node, Reg& out) {
  const std::size_t n = rows_;
  const Reg& c = eval(node->args[0]);
  const Reg& x = eval(node->args[1]);
  const Reg& y = eval(node->args[2]);
  if (node->args[1]->uniform && node->args[2]->uniform) {  // if c then 1 else 0, and the like
    if (node->store == Store::f64) {
      const double xv = x.as_f(0), yv = y.as_f(0);
      for (std::size_t r = 0; r < n; ++r) out.f[r] = c.i[r] ? xv : yv;
    } else {
      const std::int64_t xv = x.i[0], yv = y.i[0];
      const std::int64_t* cc = c.i.data();
      for (std::size_t r = 0; r < n; ++r) out.i[r] = cc[r] ? xv : yv;
    }
    return;
  }
  if (node->store == Store::f64) {
    if (x.store == Store::f64 && y.store == Store::f64)
      // Blended bit patterns: no branch to mispredict where the condition varies.
      for (std::size_t r = 0; r < n; ++r) {
        const std::uint64_t mask = 0 - static_cast<std::uint64_t>(c.i[r] != 0);
        out.f[r] = std::bit_cast<double>((std::bit_cast<std::uint64_t>(x.f[r]) & mask) |
                                         (std::bit_cast<std::uint64_t>(y.f[r]) & ~mask));
      }
    else
      for (std::size_t r = 0; r < n; ++r) out.f[r] = c.i[r] ? x.as_f(r) : y.as_f(r);
  } else {
    const std::int64_t *cc = c.i.data(), *xx = x.i.data(), *yy = y.i.data();
    for (std::size_t r = 0; r < n; ++r) out.i[r] = cc[r] ? xx[r] : yy[r];
  }
}

// compute() dispatches on the node's kind once per batch; the kinds' loops above are
// always inlined into it.
void Evaluator::compute(const Node* node, Reg& out) {
  std::uint8_t* okp = root_ok();
  const std::size_t n = rows_;
  using K = ExprNode::Kind;
  if (node->kind == K::fold) {
    fold(node);
    return;
  }
  if (!(node->uniform && (node->store == Store::f64 ? out.f.size() : out.i.size()) >= n))
    resize(out, node->store, n);
  switch (node->kind) {
    case K::constant:
      if (node->store == Store::f64)
        std::fill(out.f.begin(), out.f.end(), node->f);
      else
        std::fill(out.i.begin(), out.i.end(), node->i);
      return;
    case K::symbol:
      std::fill(out.i.begin(), out.i.end(), b_.symbol_ids[static_cast<std::size_t>(node->slot)]);
      return;
    case K::parameter:
      if (node->store == Store::f64)
        std::fill(out.f.begin(), out.f.end(), b_.param_f[static_cast<std::size_t>(node->param)]);
      else
        std::fill(out.i.begin(), out.i.end(), b_.param_i[static_cast<std::size_t>(node->param)]);
      return;
    case K::field:
      load_cells(*b_.columns[static_cast<std::size_t>(node->slot)], node->store,
                 cells_[static_cast<std::size_t>(node->element)], n, out, okp);
      return;
    case K::cell: {
      const Index* c = cells_[static_cast<std::size_t>(node->element)];
      for (std::size_t r = 0; r < n; ++r) out.i[r] = c[r];
      return;
    }
    case K::cell_field:
      compute_cell_field(node, out, okp);
      return;
    case K::item_field:
      compute_item_field(node, out, okp);
      return;
    case K::item_cell:
      for (std::size_t r = 0; r < n; ++r) out.i[r] = frame_.item[r];
      return;
    case K::present: {
      const Column& col = *b_.columns[static_cast<std::size_t>(node->slot)];
      const Index* c = cells_[static_cast<std::size_t>(node->element)];
      for (std::size_t r = 0; r < n; ++r) out.i[r] = col.present(static_cast<std::size_t>(c[r])) ? 1 : 0;
      return;
    }
    case K::accumulator:
      copy_accumulator(node, (*frame_.acc)[static_cast<std::size_t>(node->acc)], out);
      return;
    case K::fold_result: {
      // Folds never depend on a frame (no fold inside a fold), so this evaluator owns it.
      const Node* f = node->args[0];
      eval(f);
      copy_accumulator(node, fold_acc_[static_cast<std::size_t>(f->id)][static_cast<std::size_t>(node->acc)],
                       out);
      return;
    }
    case K::unary:
      compute_unary(node, out);
      return;
    case K::binary:
      compute_binary(node, out);
      return;
    case K::select:
      compute_select(node, out);
      return;
    case K::fold:
      return;  // handled above
  }
}

void Evaluator::fold(const Node* node) {
  const std::size_t k = node->init.size();
  std::vector<Reg>& acc = fold_acc_[static_cast<std::size_t>(node->id)];
  acc.resize(k);
  for (std::size_t a = 0; a < k; ++a) {
    const Reg& init = eval(node->init[a]);
    const Store store = node->acc_store[a];
    resize(acc[a], store, rows_);
    if (node->init[a]->uniform) {
      if (store == Store::f64)
        std::fill(acc[a].f.begin(), acc[a].f.end(), init.as_f(0));
      else
        std::fill(acc[a].i.begin(), acc[a].i.end(), init.i[0]);
    } else if (store == Store::f64)
      for (std::size_t r = 0; r < rows_; ++r) acc[a].f[r] = init.as_f(r);
    else
      std::copy(init.i.begin(), init.i.begin() + static_cast<std::ptrdiff_t>(rows_), acc[a].i.begin());
  }
  const View& view = *b_.view;
  const int n = node->element_dim;
  const Csr& incident = node->over == FoldOver::neighbors ? view.neighbors(n, node->p)
                        : node->over == FoldOver::faces   ? view.incident(n, n - 1)
                        : node->over == FoldOver::cofaces ? view.incident(n, n + 1)
                                                          : view.incident(n, node->item_dim);
  const Index* cells = cells_[static_cast<std::size_t>(node->element)];
  const auto id = static_cast<std::size_t>(node->id);
  if (id < b_.item_terms.size() && b_.item_terms[id])
    fold_precomputed(node, *b_.item_terms[id], incident, cells, acc);
  else if (node->flat)
    fold_flat(node, incident, cells, acc);
  else
    fold_wavefront(node, incident, cells, acc);
}

namespace {

/// The visited cells of all rows, flat, with starts[r] where row r's begin. Consecutive
/// cells (a scan) visit a slice of the CSR as it is; otherwise their rows are gathered
/// into `gathered`. Returns the flat cells (starts[rows] of them).
const Index* lay_out_visited(const Csr& incident, const Index* cells, std::size_t rows,
                             std::vector<std::size_t>& starts, std::vector<Index>& gathered) {
  starts.resize(rows + 1);
  const bool consecutive =
      rows > 0 && cells[rows - 1] - cells[0] == static_cast<Index>(rows - 1) &&
      std::adjacent_find(cells, cells + rows, [](Index x, Index y) { return y != x + 1; }) == cells + rows;
  if (consecutive) {
    const std::int64_t base = incident.offsets[static_cast<std::size_t>(cells[0])];
    for (std::size_t r = 0; r <= rows; ++r)
      starts[r] = static_cast<std::size_t>(incident.offsets[static_cast<std::size_t>(cells[0]) + r] - base);
    return incident.indices.data() + base;
  }
  std::size_t m = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    starts[r] = m;
    m += incident.row_size(static_cast<std::size_t>(cells[r]));
  }
  starts[rows] = m;
  gathered.resize(m);
  for (std::size_t r = 0; r < rows; ++r) {
    const Index* from = incident.indices.data() + incident.offsets[static_cast<std::size_t>(cells[r])];
    std::copy(from, from + (starts[r + 1] - starts[r]), gathered.data() + starts[r]);
  }
  return gathered.data();
}

/// Reduces the flat terms g of each row's visited cells into its accumulator, in
/// visiting order.
void reduce_flat(const Reg& g, Op op, bool left, const std::size_t* start, std::size_t rows, Reg& out) {
  if (out.store == Store::f64) {
    for (std::size_t r = 0; r < rows; ++r) {
      double x = out.f[r];
      if (op == Op::add && g.store == Store::f64)
        for (std::size_t i = start[r]; i < start[r + 1]; ++i) x += g.f[i];
      else
        for (std::size_t i = start[r]; i < start[r + 1]; ++i)
          x = left ? apply_op(op, x, g.as_f(i)) : apply_op(op, g.as_f(i), x);
      out.f[r] = x;
    }
    return;
  }
  const std::int64_t* gi = g.i.data();
  std::int64_t* o = out.i.data();
  if (op == Op::add) {
    for (std::size_t r = 0; r < rows; ++r) {
      std::int64_t x = o[r];
      for (std::size_t i = start[r]; i < start[r + 1]; ++i) x += gi[i];
      o[r] = x;
    }
  } else {
    for (std::size_t r = 0; r < rows; ++r) {
      std::int64_t x = o[r];
      for (std::size_t i = start[r]; i < start[r + 1]; ++i)
        x = left ? apply_op(op, x, gi[i]) : apply_op(op, gi[i], x);
      o[r] = x;
    }
  }
}

/// The runs [begin, end) of consecutive rows (cells from cells0 on) that the stencil
/// covers.
std::vector<std::pair<std::size_t, std::size_t>> stencil_runs(const Stencil& stencil, Index cells0,
                                                              std::size_t rows) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  const std::uint8_t* regular = stencil.regular.data() + cells0;
  for (std::size_t r = 0; r < rows;) {
    if (!regular[r]) {
      ++r;
      continue;
    }
    std::size_t e = r;
    while (e < rows && regular[e]) ++e;
    runs.emplace_back(r, e);
    r = e;
  }
  return runs;
}

/// A sum of precomputed terms: one contiguous pass per stencil offset over each run of
/// rows, in the rows' visiting order; the other rows one by one through the CSR.
void sum_on_stencil(const Reg& g, const std::vector<std::int8_t>& narrow, const Stencil& stencil,
                    const std::vector<std::pair<std::size_t, std::size_t>>& runs, const Index* cells,
                    const Csr& incident, std::size_t rows, Reg& out) {
  const Index* indices = incident.indices.data();
  const std::int64_t* offsets = incident.offsets.data();
  std::vector<std::uint8_t> done(rows, 0);
  const auto c0 = static_cast<std::int64_t>(cells[0]);
  for (auto [lo, hi] : runs) {
    for (std::int64_t d : stencil.deltas) {
      if (out.store == Store::f64) {
        const double* gf = g.f.data() + c0 + d;
        for (std::size_t r = lo; r < hi; ++r) out.f[r] += gf[r];
      } else if (!narrow.empty()) {
        const std::int8_t* gn = narrow.data() + c0 + d;
        std::int64_t* o = out.i.data();
        for (std::size_t r = lo; r < hi; ++r) o[r] += gn[r];
      } else {
        const std::int64_t* gi = g.i.data() + c0 + d;
        std::int64_t* o = out.i.data();
        for (std::size_t r = lo; r < hi; ++r) o[r] += gi[r];
      }
    }
    std::fill(done.begin() + static_cast<std::ptrdiff_t>(lo), done.begin() + static_cast<std::ptrdiff_t>(hi),
              1);
  }
  // The other rows, one by one.
  for (std::size_t r = 0; r < rows; ++r) {
    if (done[r]) continue;
    const auto c = static_cast<std::size_t>(cells[r]);
    if (out.store == Store::f64)
      for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i)
        out.f[r] += g.f[static_cast<std::size_t>(indices[i])];
    else
      for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i)
        out.i[r] += g.i[static_cast<std::size_t>(indices[i])];
  }
}

/// Reduces the precomputed terms of each row's visited cells, read through the CSR,
/// into its accumulator in visiting order.
void reduce_through_csr(const Reg& g, Op op, bool left, const Index* cells, const Csr& incident,
                        std::size_t rows, Reg& out) {
  const Index* indices = incident.indices.data();
  const std::int64_t* offsets = incident.offsets.data();
  if (out.store == Store::f64) {
    for (std::size_t r = 0; r < rows; ++r) {
      const auto c = static_cast<std::size_t>(cells[r]);
      double x = out.f[r];
      if (op == Op::add && g.store == Store::f64)
        for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i)
          x += g.f[static_cast<std::size_t>(indices[i])];
      else
        for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i) {
          const double v = g.as_f(static_cast<std::size_t>(indices[i]));
          x = left ? apply_op(op, x, v) : apply_op(op, v, x);
        }
      out.f[r] = x;
    }
    return;
  }
  const std::int64_t* gi = g.i.data();
  std::int64_t* o = out.i.data();
  for (std::size_t r = 0; r < rows; ++r) {
    const auto c = static_cast<std::size_t>(cells[r]);
    std::int64_t x = o[r];
    if (op == Op::add)
      for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i) x += gi[indices[i]];
    else
      for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i) {
        const std::int64_t v = gi[indices[i]];
        x = left ? apply_op(op, x, v) : apply_op(op, v, x);
      }
    o[r] = x;
  }
}

}  // namespace

void Evaluator::fold_flat(const Node* node, const Csr& incident, const Index* cells, std::vector<Reg>& acc) {
  const Index* items = lay_out_visited(incident, cells, rows_, starts_, items_);
  const std::size_t m = starts_[rows_];
  // The elements' cells repeated for each visited cell, for terms that read them.
  std::vector<const Index*> columns(cells_.size(), nullptr);
  if (node->terms_read_elements) {
    expanded_.resize(cells_.size());
    for (std::size_t e = 0; e < cells_.size(); ++e) {
      if (!cells_[e]) continue;
      expanded_[e].resize(m);
      for (std::size_t r = 0; r < rows_; ++r)
        std::fill(expanded_[e].begin() + static_cast<std::ptrdiff_t>(starts_[r]),
                  expanded_[e].begin() + static_cast<std::ptrdiff_t>(starts_[r + 1]), cells_[e][r]);
      columns[e] = expanded_[e].data();
    }
  }
  if (!flat_child_) flat_child_.reset(new Evaluator(b_, nullptr));
  Evaluator& c = *flat_child_;
  c.reset(m, columns);
  c.frame_.item = items;
  c.frame_.acc = nullptr;
  for (std::size_t a = 0; a < acc.size(); ++a)
    reduce_flat(c.eval(node->flat_term[a]), node->flat_op[a], node->acc_left[a] != 0, starts_.data(), rows_,
                acc[a]);
  if (std::find(c.ok.begin(), c.ok.end(), 0) == c.ok.end()) return;
  std::uint8_t* okp = root_ok();
  for (std::size_t r = 0; r < rows_; ++r)
    for (std::size_t i = starts_[r]; i < starts_[r + 1]; ++i)
      if (!c.ok[i]) okp[r] = 0;
}

void Evaluator::fold_precomputed(const Node* node, const ItemTerms& pre, const Csr& incident,
                                 const Index* cells, std::vector<Reg>& acc) {
  std::uint8_t* okp = root_ok();
  // Consecutive rows in a structured region read their neighbours at fixed offsets.
  const Stencil* stencil = nullptr;
  if (node->over == FoldOver::neighbors && rows_ > 0 &&
      cells[rows_ - 1] - cells[0] == static_cast<Index>(rows_ - 1)) {
    if (!stencil_) stencil_ = &b_.view->neighbor_stencil(node->element_dim, node->p);
    if (!stencil_->deltas.empty()) stencil = stencil_;
  }
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // [begin, end) rows on the stencil
  if (stencil) runs = stencil_runs(*stencil, cells[0], rows_);
  for (std::size_t a = 0; a < acc.size(); ++a) {
    const Reg& g = pre.terms[a];
    const Op op = node->flat_op[a];
    Reg& out = acc[a];
    if (stencil && op == Op::add && ((out.store == Store::f64) == (g.store == Store::f64)))
      sum_on_stencil(g, pre.narrow[a], *stencil, runs, cells, incident, rows_, out);
    else
      reduce_through_csr(g, op, node->acc_left[a] != 0, cells, incident, rows_, out);
  }
  if (pre.all_ok) return;
  const Index* indices = incident.indices.data();
  const std::int64_t* offsets = incident.offsets.data();
  for (std::size_t r = 0; r < rows_; ++r) {
    const auto c = static_cast<std::size_t>(cells[r]);
    for (std::int64_t i = offsets[c]; i < offsets[c + 1]; ++i)
      if (!pre.ok[static_cast<std::size_t>(indices[i])]) okp[r] = 0;
  }
}

ItemTerms::~ItemTerms() {
  for (Reg& r : terms) {
    topocoll::detail::ScratchPool<double>::give(std::move(r.f));
    topocoll::detail::ScratchPool<std::int64_t>::give(std::move(r.i));
  }
  topocoll::detail::ScratchPool<std::uint8_t>::give(std::move(ok));
  for (auto& v : narrow) topocoll::detail::ScratchPool<std::int8_t>::give(std::move(v));
}

ItemTerms evaluate_item_terms(const Binding& b, const Node* fold, int threads) {
  const auto cells = static_cast<std::size_t>(b.view->count(fold->item_dim));
  const std::size_t k = fold->flat_term.size();
  ItemTerms out;
  out.terms.resize(k);
  for (std::size_t a = 0; a < k; ++a) {
    // Recycled buffers: every entry is written below.
    if (fold->flat_term[a]->store == Store::f64)
      out.terms[a].f = topocoll::detail::ScratchPool<double>::take();
    else
      out.terms[a].i = topocoll::detail::ScratchPool<std::int64_t>::take();
    resize(out.terms[a], fold->flat_term[a]->store, cells);
  }
  out.ok = topocoll::detail::ScratchPool<std::uint8_t>::take();
  out.ok.resize(cells);
  constexpr std::size_t batch = 1024;
  topocoll::detail::parallel_chunks(cells, threads, [&](std::size_t, std::size_t lo, std::size_t hi) {
    Evaluator ev(b);
    std::vector<Index> items(batch);
    for (std::size_t start = lo; start < hi; start += batch) {
      const std::size_t n = std::min(batch, hi - start);
      for (std::size_t i = 0; i < n; ++i) items[i] = static_cast<Index>(start + i);
      ev.reset(n, {});
      ev.frame_.item = items.data();
      for (std::size_t a = 0; a < k; ++a) {
        const Reg& g = ev.eval(fold->flat_term[a]);
        if (g.store == Store::f64)
          std::copy(g.f.begin(), g.f.begin() + static_cast<std::ptrdiff_t>(n),
                    out.terms[a].f.begin() + static_cast<std::ptrdiff_t>(start));
        else
          std::copy(g.i.begin(), g.i.begin() + static_cast<std::ptrdiff_t>(n),
                    out.terms[a].i.begin() + static_cast<std::ptrdiff_t>(start));
      }
      std::copy(ev.ok.begin(), ev.ok.begin() + static_cast<std::ptrdiff_t>(n),
                out.ok.begin() + static_cast<std::ptrdiff_t>(start));
    }
  });
  out.all_ok = std::find(out.ok.begin(), out.ok.end(), 0) == out.ok.end();
  // Small integers also as bytes: a stencil pass then streams an eighth of the data.
  out.narrow.resize(k);
  for (std::size_t a = 0; a < k; ++a) {
    if (out.terms[a].store != Store::i64 || cells == 0) continue;
    const std::int64_t* v = out.terms[a].i.data();
    const std::size_t pieces = topocoll::detail::chunks(cells, threads);
    std::vector<std::uint8_t> fits(pieces, 1);
    topocoll::detail::parallel_chunks(cells, threads, [&](std::size_t c, std::size_t lo, std::size_t hi) {
      std::int64_t low = 0, high = 0;
      for (std::size_t i = lo; i < hi; ++i) {
        low = std::min(low, v[i]);
        high = std::max(high, v[i]);
      }
      fits[c] = low >= -128 && high <= 127;
    });
    if (std::find(fits.begin(), fits.end(), 0) != fits.end()) continue;
    out.narrow[a] = topocoll::detail::ScratchPool<std::int8_t>::take();
    out.narrow[a].resize(cells);
    std::int8_t* n8 = out.narrow[a].data();
    topocoll::detail::parallel_chunks(cells, threads, [&](std::size_t, std::size_t lo, std::size_t hi) {
      for (std::size_t i = lo; i < hi; ++i) n8[i] = static_cast<std::int8_t>(v[i]);
    });
  }
  return out;
}

std::vector<const Node*> item_only_folds(std::span<const Node* const> roots) {
  std::vector<const Node*> found, stack(roots.begin(), roots.end());
  std::vector<const Node*> seen;
  while (!stack.empty()) {
    const Node* n = stack.back();
    stack.pop_back();
    if (!n || std::find(seen.begin(), seen.end(), n) != seen.end()) continue;
    seen.push_back(n);
    if (n->kind == ExprNode::Kind::fold) {
      if (n->flat && !n->terms_read_elements) found.push_back(n);
      stack.insert(stack.end(), n->init.begin(), n->init.end());
      continue;
    }
    stack.insert(stack.end(), n->args.begin(), n->args.end());
  }
  std::sort(found.begin(), found.end(), [](const Node* x, const Node* y) { return x->id < y->id; });
  return found;
}

void Evaluator::fold_wavefront(const Node* node, const Csr& incident, const Index* cells,
                               std::vector<Reg>& acc) {
  const std::size_t k = acc.size();
  std::size_t longest = 0;
  for (std::size_t r = 0; r < rows_; ++r)
    longest = std::max(longest, incident.row_size(static_cast<std::size_t>(cells[r])));
  if (!wave_child_) wave_child_.reset(new Evaluator(b_, this));
  Evaluator& c = *wave_child_;
  items_.resize(rows_);
  std::vector<Reg> next(k);
  for (std::size_t slot = 0; slot < longest; ++slot) {
    for (std::size_t r = 0; r < rows_; ++r) {
      const auto row = incident.row(static_cast<std::size_t>(cells[r]));
      items_[r] = slot < row.size() ? row[slot] : -1;
    }
    c.reset(rows_, cells_);
    c.frame_.item = items_.data();
    c.frame_.acc = &acc;
    // Every accumulator steps from the previous values at once.
    for (std::size_t a = 0; a < k; ++a) next[a] = c.eval(node->step[a]);
    for (std::size_t a = 0; a < k; ++a)
      for (std::size_t r = 0; r < rows_; ++r) {
        if (items_[r] < 0) continue;
        if (acc[a].store == Store::f64)
          acc[a].f[r] = next[a].as_f(r);
        else
          acc[a].i[r] = next[a].i[r];
      }
  }
}

}  // namespace topocoll::rewrite::detail
