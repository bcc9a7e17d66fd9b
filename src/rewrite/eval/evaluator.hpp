#pragma once
// The columnar evaluator of compiled expressions. A batch of rows (matches, or
// candidate cells) is evaluated node by node, each node one tight loop over the
// rows, so that built-in right-hand sides cost nanoseconds per cell and node, and
// no callback or per-cell interpretation happens.
//
// Folds run in one of two ways, fixed when compiling:
//  - flat: when every accumulator steps as acc (op) g with g free of accumulators
//    (sums, counts, products, min, max, and, or), g is evaluated once over all the
//    visited cells of the batch laid out flat, then reduced per row in visiting
//    order: the result is the one the sequential definition gives, bit for bit;
//  - wavefront: otherwise, the k-th visited cell of every row at once, k = 0, 1, ...
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "topocoll/rewrite/expr.hpp"
#include "topocoll/values/column.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll::rewrite::detail {

/// How a value is held during evaluation: float64 as double; int64, bool (0/1),
/// symbol ids and cell ids as int64.
enum class Store : std::uint8_t { f64, i64 };

struct Node {
  int id = -1;  // index in Program::nodes (the evaluator's memo slot)
  ExprNode::Kind kind = ExprNode::Kind::constant;
  Op op = Op::add;
  FoldOver over = FoldOver::neighbors;
  FieldType type = FieldType::float64();
  Store store = Store::f64;
  int element = -1;
  int slot = -1;                     // column slot (field loads), symbol slot (symbols)
  int param = -1;                    // parameter slot
  double f = 0;                      // constant
  std::int64_t i = 0;                // constant
  int acc = -1;                      // accumulator index (accumulator, fold_result)
  int item_dim = -1;                 // fold: dimension of the visited cells
  int element_dim = -1;              // fold: dimension of the element whose incident cells it visits
  int p = -1;                        // fold over neighbours: the neighbourhood
  bool in_frame = false;             // depends on a fold's accumulator or visited cell
  bool uniform = false;              // the same value on every row (constant, symbol, parameter)
  bool terms_read_elements = false;  // flat fold: a term reads a pattern element
  // cell_field: the float64 cell fields read through the same reference (itself
  // included), gathered in one pass.
  std::vector<const Node*> gather_group;
  std::vector<const Node*> args;
  // Folds: initial values and steps per accumulator; flat folds also have, per
  // accumulator, the operator, the term g and whether acc is its left operand.
  std::vector<const Node*> init, step;
  bool flat = false;
  std::vector<Op> flat_op;
  std::vector<const Node*> flat_term;
  std::vector<std::uint8_t> acc_left;
  std::vector<Store> acc_store;
};

struct ItemTerms;

/// The columns and parameter values an evaluation reads, resolved per apply.
struct Binding {
  std::vector<Column*> columns;  // per slot
  std::vector<double> param_f;   // per parameter slot
  std::vector<std::int64_t> param_i;
  std::vector<std::int32_t> symbol_ids;  // per symbol slot, in the complex's symbol table
  const View* view = nullptr;
  int n = 0, p = 0;
  std::size_t nodes = 0;                     // the program's node count
  std::vector<const ItemTerms*> item_terms;  // per fold node id, when precomputed (else empty or null)
};

/// Evaluates the terms of `fold` (flat, reading only visited cells) for every cell
/// of its visited dimension, on `threads` threads.
ItemTerms evaluate_item_terms(const Binding& binding, const Node* fold, int threads);

/// The flat folds reachable from `roots` whose terms read only the visited cells.
std::vector<const Node*> item_only_folds(std::span<const Node* const> roots);

struct Reg {
  Store store = Store::f64;
  std::vector<double> f;
  std::vector<std::int64_t> i;
  double as_f(std::size_t r) const { return store == Store::f64 ? f[r] : static_cast<double>(i[r]); }
};

/// The terms of a flat fold that reads only its visited cells (not the matched
/// elements), evaluated once per step for every cell of the visited dimension:
/// rows that visit the same cell then share one evaluation.
struct ItemTerms {
  ItemTerms() = default;
  ItemTerms(ItemTerms&&) = default;
  ~ItemTerms();                  // the buffers go back to the thread's scratch pool
  std::vector<Reg> terms;        // per accumulator, one value per cell
  std::vector<std::uint8_t> ok;  // per cell: its evaluation read only present fields
  bool all_ok = true;
  std::vector<std::vector<std::int8_t>> narrow;  // per accumulator: int64 terms that fit a byte (else empty)
};

/// Evaluates nodes over `rows` rows whose element k is at cells[k][row]. Reusable:
/// reset() starts a new batch and keeps the buffers, so a worker allocates once.
class Evaluator {
 public:
  explicit Evaluator(const Binding& binding);
  ~Evaluator();
  void reset(std::size_t rows, std::span<const Index* const> cells);
  /// The node's values over the batch (memoised until the next reset).
  const Reg& eval(const Node* node);
  /// Rows whose evaluation read an absent field (0): a failed test, or an error.
  std::vector<std::uint8_t> ok;
  std::size_t rows() const { return rows_; }

 private:
  struct Frame {
    const Index* item = nullptr;  // the visited cell per row, -1 when none
    const std::vector<Reg>* acc = nullptr;
  };
  Evaluator(const Binding& binding, Evaluator* parent);
  void compute(const Node* node, Reg& out);
  // compute()'s steps by node kind, defined and called in evaluator.cpp only, and
  // inlined there: the dispatch per node and batch stays one switch.
  [[gnu::always_inline]] inline void compute_cell_field(const Node* node, Reg& out, std::uint8_t* okp);
  [[gnu::always_inline]] inline void gather_float_fields(const Node* node, const std::int64_t* ref,
                                                         const Column& col, Reg& out, std::uint8_t* okp);
  [[gnu::always_inline]] inline void compute_item_field(const Node* node, Reg& out, std::uint8_t* okp);
  [[gnu::always_inline]] inline void copy_accumulator(const Node* node, const Reg& a, Reg& out) const;
  [[gnu::always_inline]] inline void compute_unary(const Node* node, Reg& out);
  [[gnu::always_inline]] inline void compute_binary(const Node* node, Reg& out);
  [[gnu::always_inline]] inline void compute_select(const Node* node, Reg& out);
  void fold(const Node* node);
  void fold_flat(const Node* node, const Csr& incident, const Index* cells, std::vector<Reg>& acc);
  void fold_precomputed(const Node* node, const ItemTerms& pre, const Csr& incident, const Index* cells,
                        std::vector<Reg>& acc);
  friend ItemTerms evaluate_item_terms(const Binding&, const Node*, int);
  void fold_wavefront(const Node* node, const Csr& incident, const Index* cells, std::vector<Reg>& acc);
  std::uint8_t* root_ok();

  const Binding& b_;
  std::size_t rows_ = 0;
  std::vector<const Index*> cells_;
  Evaluator* parent_ = nullptr;  // wavefront child: delegates what does not depend on the frame
  Frame frame_;
  std::vector<Reg> regs_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t generation_ = 1;
  std::vector<std::vector<Reg>> fold_acc_;  // per fold node id: the accumulators
  // Scratch of folds: the evaluators of flat terms (over the visited cells) and of
  // wavefront steps (over the rows, delegating to this one).
  std::unique_ptr<Evaluator> flat_child_, wave_child_;
  std::vector<Index> items_;
  std::vector<std::size_t> starts_;
  std::vector<std::vector<Index>> expanded_;
  const Stencil* stencil_ = nullptr;  // of the transformation's neighbourhood, once looked up
};

}  // namespace topocoll::rewrite::detail
