#pragma once
// Expressions of rule tests, guards and right-hand sides: a small typed tree that
// the future MGS-syntax compiler will emit, and that topocoll compiles into a
// columnar program evaluated over batches of matches (no callback, no per-cell
// interpretation). Node constructors are the IR's API.
//
// Types are those of fields (float64, int64, bool, symbol, cell<k>; vec<n> fields can
// be copied but not computed on). int64 mixes with float64 by promotion; comparisons
// and logic give bool; symbols and cells compare for equality.
#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "topocoll/values/record.hpp"

namespace topocoll::rewrite {

enum class Op : std::uint8_t {
  add,
  sub,
  mul,
  div,
  min,
  max,  // arithmetic (float64 or int64)
  eq,
  ne,
  lt,
  le,
  gt,
  ge,  // comparisons -> bool
  logical_and,
  logical_or,  // bool x bool -> bool
  neg,
  logical_not,
  sqrt,
  abs,
  to_float,  // unary
  cos,
  sin,
  exp,
  log,  // unary, float64
};

/// Which incident cells a fold visits.
enum class FoldOver : std::uint8_t {
  neighbors,  ///< the transformation's p-neighbours of the cell (MGS neighborsfold)
  faces,      ///< the cell's faces (facesfold)
  cofaces,    ///< the cell's cofaces (cofacesfold)
  incident,   ///< the cells of dimension `dim` incident to the cell (faces of faces, ...)
};

struct ExprNode;
using Expr = std::shared_ptr<const ExprNode>;

struct ExprNode {
  enum class Kind : std::uint8_t {
    constant,     ///< value
    symbol,       ///< 'name: a symbol, interned when the transformation is compiled
    parameter,    ///< name: a transformation parameter ([delta_t = 0.01])
    field,        ///< element.name: a field of a matched element
    cell,         ///< the matched element itself, as a cell reference
    cell_field,   ///< self.(args[0]).name: a field of the cell args[0] refers to
    unary,        ///< op args[0]
    binary,       ///< args[0] op args[1]
    select,       ///< if args[0] then args[1] else args[2]
    fold,         ///< fold over cells: the accumulator fields `names` start at args[0..k) and
                  ///< step to args[k..2k) for each visited cell, in increasing id order
    fold_result,  ///< the field `name` of the fold args[0]
    accumulator,  ///< inside a fold body: the accumulator field `name`
    item_field,   ///< inside a fold body: the field `name` of the visited cell
    item_cell,    ///< inside a fold body: the visited cell
    present,      ///< whether element.name holds a value (MGS: x.name != <undef>); a bool
  };
  Kind kind = Kind::constant;
  Op op = Op::add;
  FoldOver over = FoldOver::neighbors;
  int element = -1;  ///< pattern element (field, cell, fold)
  int dim = -1;      ///< fold over incident cells: their dimension
  std::string name;
  Value value = 0.0;
  std::vector<std::string> names;  ///< fold accumulator fields
  std::vector<Expr> args;
  int depth = 1;  ///< of the tree below this node, shared subexpressions counted once per path
};

/// The deepest expression the constructors make: compiling, evaluating and printing
/// recurse on the tree, so a deeper one (a rule a front end inlined into 2^13
/// levels) is a ValueError when it is built, not a stack overflow later.
inline constexpr int max_expr_depth = 1000;

// -- Constructors ----------------------------------------------------------------
Expr constant(Value value);
/// A symbol by name ('token); symbols in `constant` must come from the same complex.
Expr symbol(std::string name);
Expr parameter(std::string name);
/// The field `name` of the matched element `element` (its index in the pattern).
Expr field(int element, std::string name);
/// The matched element `element` as a cell reference (compares with cell fields,
/// and orders by id).
Expr cell(int element);
/// Whether field `name` of the matched element holds a value: false where it is
/// absent, and on every cell when the cells have no such field. Reading an absent
/// field fails the match instead; this is the test for MGS's empty value, <undef>.
Expr present(int element, std::string name);
/// self.(reference).name: a field of the cell that the cell expression refers to.
Expr cell_field(Expr reference, std::string name);
Expr unary(Op op, Expr a);
Expr binary(Op op, Expr a, Expr b);
Expr select(Expr condition, Expr if_true, Expr if_false);
/// A fold of the element's incident cells (in increasing id order) into the
/// accumulator fields `names`, starting at `initial`, each visit computing `step`
/// from accumulator(...), item_field(...) and item_cell().
Expr fold(FoldOver over, int element, std::vector<std::string> names, std::vector<Expr> initial,
          std::vector<Expr> step);
/// A fold over the cells of dimension `dim` incident to the element (for a vertex
/// and dim = 2: the 2-cells around it).
Expr incident_fold(int element, int dim, std::vector<std::string> names, std::vector<Expr> initial,
                   std::vector<Expr> step);
Expr fold_result(Expr fold, std::string name);
Expr accumulator(std::string name);
Expr item_field(std::string name);
Expr item_cell();

// Arithmetic spelt as C++ operators (comparisons are named: == on Expr compares
// pointers, as it does for any shared_ptr).
Expr operator+(Expr a, Expr b);
Expr operator-(Expr a, Expr b);
Expr operator*(Expr a, Expr b);
Expr operator/(Expr a, Expr b);
Expr operator-(Expr a);
Expr operator+(Expr a, double b);
Expr operator-(Expr a, double b);
Expr operator*(Expr a, double b);
Expr operator/(Expr a, double b);
Expr operator+(double a, Expr b);
Expr operator-(double a, Expr b);
Expr operator*(double a, Expr b);
Expr operator/(double a, Expr b);
Expr eq(Expr a, Expr b);
Expr ne(Expr a, Expr b);
Expr lt(Expr a, Expr b);
Expr le(Expr a, Expr b);
Expr gt(Expr a, Expr b);
Expr ge(Expr a, Expr b);
Expr all_of(Expr a, Expr b);  ///< a && b
Expr any_of(Expr a, Expr b);  ///< a || b
Expr negation(Expr a);        ///< !a

/// A readable rendering, for explain() and error messages; elements print by their
/// names where given (else $k), shared subexpressions as `let t1 = ... in`.
std::string to_string(const Expr& e, std::span<const std::string> element_names = {});

/// Renders several expressions with their shared subexpressions bound once:
/// share() every root, then print each; lets() are the bindings made, in order.
class ExprPrinter {
 public:
  explicit ExprPrinter(std::span<const std::string> element_names = {})
      : names_(element_names.begin(), element_names.end()) {}
  void share(const Expr& e);
  std::string operator()(const Expr& e);
  const std::vector<std::pair<std::string, std::string>>& lets() const { return lets_; }

 private:
  void render(const Expr& e, std::ostream& out, bool top);
  /// The let binding that prints `e` (rendered and named on first use).
  const std::string& let_name(const Expr& e);
  std::string element_name(int k) const;
  void render_binary(const ExprNode& e, std::ostream& out);
  void render_fold(const ExprNode& e, std::ostream& out);
  std::vector<std::string> names_;
  std::unordered_map<const ExprNode*, int> uses_;
  std::unordered_map<const ExprNode*, std::string> let_names_;
  std::vector<std::pair<std::string, std::string>> lets_;
};

}  // namespace topocoll::rewrite
