#pragma once
// The compiler of rule expressions (private to the rewrite module): names resolved
// to column slots, types checked, folds classified (see program.hpp). Used by path
// transformations and by patches, whose elements have dimensions of their own.
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/check.hpp"
#include "rewrite/compile/compiled_rule.hpp"
#include "topocoll/complex/complex.hpp"

namespace topocoll::rewrite::detail {

/// What the expressions of one transformation or patch may read.
struct CompileContext {
  std::string what;  ///< "transformation 'token'", for messages
  const std::map<std::string, Value>* parameters = nullptr;
  std::vector<int> dims;               ///< the dimension of each element
  std::vector<std::uint8_t> repeated;  ///< elements only their own test/replacement may read
  int p = -1;                          ///< the neighbourhood of neighborsfold (-1: none)
  /// How messages call an element and the test over several: a path rule's
  /// "element"/"guard", a patch's "clause"/"predicate".
  const char* element_word = "element";
  const char* guard_word = "the rule's guard";
};

inline bool numeric(FieldType t) {
  return t == FieldType::float64() || t == FieldType::int64();
}
inline Store store_of(FieldType t) {
  return t == FieldType::float64() ? Store::f64 : Store::i64;
}

/// Compiles the expressions of one rule (tests, guard, replacements) with its
/// error context.
class ExprCompiler {
 public:
  ExprCompiler(Program& program, Complex& complex, const CompileContext& context)
      : program_(program), complex_(complex), ctx_(context) {}

  /// Which elements an expression may read, and where the errors point.
  struct Scope {
    std::string where;      // "rule 'r', element 2" ...
    int only_element = -1;  // >= 0: a test, of that element only
    int repeated_ok = -1;   // a repeated element that may be read (its replacement)
  };

  const Node* compile(const Expr& e, const Scope& scope);

 private:
  struct Frame {
    int item_dim;
    std::vector<std::string> names;
    std::vector<FieldType> types;
  };
  /// step == acc(a) (op) term with term free of accumulators, possibly under
  /// selects with acc-free conditions (if c then acc - x else acc + y is
  /// acc + (if c then -x else y), exactly in IEEE arithmetic).
  struct Flat {
    Op op;
    const Node* term;
    bool acc_left;
  };

  [[noreturn]] void fail(const std::string& what) const;
  [[noreturn]] void fail_type(const std::string& what) const;
  Node* node(const ExprNode& e, FieldType type);
  FieldType field_type(int dim, const std::string& name, const char* role) const;
  void check_element(int k) const;

  const Node* walk(const Expr& e);
  // One per expression kind, called by walk.
  Node* walk_constant(const ExprNode& e);
  Node* walk_symbol(const ExprNode& e);
  Node* walk_parameter(const ExprNode& e);
  Node* walk_field(const ExprNode& e);
  Node* walk_cell(const ExprNode& e);
  Node* walk_cell_field(const ExprNode& e);
  Node* walk_unary(const ExprNode& e);
  Node* walk_binary(const ExprNode& e);
  Node* walk_select(const ExprNode& e);
  Node* walk_fold(const ExprNode& e);
  Node* walk_fold_result(const ExprNode& e);
  Node* walk_accumulator(const ExprNode& e);
  Node* walk_item_field(const ExprNode& e);
  Node* walk_item_cell(const ExprNode& e);
  Node* walk_present(const ExprNode& e);
  /// The dimension of the cells a fold over element e.element visits, and the fold's
  /// name for messages; fails where such a fold cannot be compiled.
  int fold_item_dim(const ExprNode& e, const char*& kind) const;

  Node* derived(ExprNode::Kind kind, Op op, FieldType type, std::vector<const Node*> args);
  static bool reads_element(const Node* n);
  static bool reads_accumulator(const Node* n);
  std::optional<Flat> flat_step(const Node* s, int a);
  void flatten(Node* fold);

  Program& program_;
  Complex& complex_;
  const CompileContext& ctx_;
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

}  // namespace topocoll::rewrite::detail
