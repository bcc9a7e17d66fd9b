#pragma once
// The columnar evaluator of compiled expressions. A batch of rows (matches, or
// candidate cells) is evaluated node by node, each node one tight loop over the
// rows, so built-in right-hand sides cost a few nanoseconds per cell and node.
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "topocoll/pattern/expr.hpp"
#include "topocoll/values/column.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll::pattern::detail {

/// How a value is held during evaluation: float64 as double; int64, bool (0/1),
/// symbol ids and cell ids as int64.
enum class Store : std::uint8_t { f64, i64 };

struct Node {
  ExprNode::Kind kind = ExprNode::Kind::constant;
  Op op = Op::add;
  FoldOver over = FoldOver::neighbors;
  FieldType type = FieldType::float64();
  Store store = Store::f64;
  int element = -1;
  int slot = -1;        // column slot (field loads), symbol slot (symbols)
  int param = -1;       // parameter slot
  double f = 0;         // constant
  std::int64_t i = 0;   // constant
  int acc = -1;         // accumulator index (accumulator, fold_result)
  int item_dim = -1;    // fold: dimension of the visited cells
  bool in_frame = false;  // depends on a fold's accumulator or item
  std::vector<const Node*> args;
  std::vector<const Node*> init, step;  // fold
};

/// The columns and parameter values an evaluation reads, resolved per apply.
struct Binding {
  std::vector<Column*> columns;      // per slot
  std::vector<CellId> column_rows;   // per slot: rows of that dimension
  std::vector<double> param_f;       // per parameter slot
  std::vector<std::int64_t> param_i;
  std::vector<std::int32_t> symbol_ids;  // per symbol slot, in the complex's symbol table
  const View* view = nullptr;
  int n = 0, p = 0;
};

struct Reg {
  Store store = Store::f64;
  std::vector<double> f;
  std::vector<std::int64_t> i;
  double as_f(std::size_t r) const { return store == Store::f64 ? f[r] : static_cast<double>(i[r]); }
};

/// Evaluates nodes over `rows` rows whose element k is at cells[k][row].
class Evaluator {
 public:
  Evaluator(const Binding& binding, std::size_t rows, std::span<const Index* const> cells);
  /// The node's values (memoised for this batch).
  const Reg& eval(const Node* node);
  /// Rows whose evaluation read an absent field (0): a failed test, or an error.
  std::vector<std::uint8_t> ok;
  std::size_t rows() const { return rows_; }

 private:
  struct Frame {
    std::vector<std::int64_t> item;  // the visited cell per row, -1 when none
    int item_dim = -1;
    std::vector<Reg> acc;
  };
  Evaluator(const Evaluator& parent, Frame* frame);
  void compute(const Node* node, Reg& out);
  void fold(const Node* node, Reg& out);

  const Binding& b_;
  std::size_t rows_;
  std::span<const Index* const> cells_;
  const Evaluator* parent_ = nullptr;
  Frame* frame_ = nullptr;
  std::unordered_map<const Node*, Reg> memo_;
  std::unordered_map<const Node*, std::vector<Reg>> folds_;
};

}  // namespace topocoll::pattern::detail
