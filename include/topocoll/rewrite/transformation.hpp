#pragma once
// Transformations (MGS): functions defined by cases on a topological collection.
// An <n, p> path transformation has rules `pattern => replacement`: a pattern is a
// sequence of elements matching a path of n-cells in which consecutive cells are
// p-neighbours (never visiting a cell twice); the replacement gives one value per
// matched element (element-wise substitution).
//
// This is the IR: the future rule language compiles to it, and so does the Python
// DSL (topocoll.rules).
#include <climits>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "topocoll/rewrite/expr.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::rewrite {

/// One element of a pattern.
struct Element {
  std::string name;                   ///< binds the matched cell ("" when unnamed)
  std::optional<std::string> symbol;  ///< 'symbol: the value field equals this symbol
  std::string record_type;            ///< e:Edge: the cell's value is of this record type ("": any)
  Expr test;  ///< a predicate on this element (fields of this element only); null: none
  /// Repetition: x+ (min 1) or x* (min 0); a run of consecutive cells each passing
  /// the element's tests. Runs extend greedily, at each step to the smallest-id
  /// unvisited neighbour that passes, up to max_repeat cells.
  int min_repeat = 1, max_repeat = 1;
  bool wildcard() const { return !symbol && record_type.empty() && !test; }
};

// The C++ spelling of pattern elements.
/// 'symbol (or x:'symbol): the value field holds this symbol.
Element sym(std::string symbol, std::string name = "");
/// _ (or a bare name x): any cell.
Element any(std::string name = "");
/// x:Type: the cell's value is of the record type.
Element typed(std::string record_type, std::string name = "");
/// x/test: any cell passing the test, which reads this element by its index in the
/// pattern (field(k, ...)).
Element such_that(Expr test, std::string name = "");
/// x+ (min 1) or x* (min 0): a run of cells passing e's tests.
Element repeated(Element e, int min_repeat, int max_repeat = INT_MAX);

/// What a rule writes into one matched element.
struct Replacement {
  enum class Kind : std::uint8_t {
    keep,    ///< the value is unchanged (MGS: the element itself, e.g. `v`)
    fuse,    ///< value + {assignments}: the listed fields are set, the others kept
    record,  ///< {assignments}: the value becomes exactly this record
    copy,    ///< the value of another matched element (`source`)
  };
  Kind kind = Kind::keep;
  std::vector<std::pair<std::string, Expr>> assignments;
  /// Fields made absent (MGS: the value <undef>, an empty position); with keep or
  /// fuse. A field the cells do not have is left alone.
  std::vector<std::string> absent;
  int source = -1;

  static Replacement keep_value() { return {}; }
  /// A bare value (a symbol, a number): writes the transformation's value field.
  static Replacement value(Expr e);
  static Replacement fuse_with(std::vector<std::pair<std::string, Expr>> assignments);
  static Replacement new_record(std::vector<std::pair<std::string, Expr>> assignments);
  static Replacement copy_of(int element);
};

/// A right-hand side computed by a C++ function: given the matched cells (path
/// order; a repeated element contributes each of its cells) and the collection
/// before the step, it returns one record per matched cell, fused into the cell.
using RhsFunction = std::function<std::vector<Record>(const Complex& self, std::span<const CellId> cells)>;
/// A guard computed by a C++ function.
using GuardFunction = std::function<bool(const Complex& self, std::span<const CellId> cells)>;

struct Rule {
  std::string name;  ///< for messages and statistics ("rule 1" when empty)
  std::vector<Element> pattern;
  Expr guard;  ///< over the fields of any elements; null: none
  GuardFunction guard_function;
  std::vector<Replacement> replacement;  ///< one per pattern element (built-in right-hand side)
  RhsFunction function;                  ///< or this (then `replacement` is empty)
  double rate = 1.0;                     ///< for the gillespie strategy
};

struct Transformation {
  std::string name = "transformation";
  int n = 0;                                ///< the dimension of the matched cells
  int p = 1;                                ///< the neighbourhood (p != n)
  std::string value_field = "value";        ///< where bare values ('token) are read and written
  std::map<std::string, Value> parameters;  ///< names with their default values
  std::vector<Rule> rules;                  ///< tried in textual order
};

}  // namespace topocoll::rewrite
