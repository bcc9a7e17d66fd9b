#pragma once
// The program of compiled expressions (private to the rewrite module): its nodes and
// the column, parameter and symbol slots they read, resolved per apply by bind().
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rewrite/eval/evaluator.hpp"
#include "topocoll/complex/complex.hpp"

namespace topocoll::rewrite::detail {

/// Everything the compiled expressions of a transformation or a patch evaluate with.
struct Program {
  std::vector<std::unique_ptr<Node>> nodes;
  std::vector<std::pair<int, std::string>> slots;  ///< (dimension, field) per column slot
  std::vector<std::string> params;                 ///< parameter names per slot
  /// Symbol names per slot: ids are resolved in each complex's table when bound, so
  /// that a transformation applies to any complex with the fields it reads.
  std::vector<std::string> symbols;
  int symbol_slot(const std::string& name);
  std::vector<Value> param_defaults;
  int slot(int dim, const std::string& field);
};

/// Resolves the slots and parameters of `program` on `complex` for one apply.
Binding bind(const Program& program, Complex& complex, const std::map<std::string, Value>& params, int n,
             int p);

}  // namespace topocoll::rewrite::detail
