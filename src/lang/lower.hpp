#pragma once
// Lowering MGS expressions to the rule IR. Expressions are evaluated at compile
// time over *abstract values* (Val): an IR expression, a pattern element, a cell
// reference, the visited cell of a fold, a record of values, a function. A `let`
// binds a Val, a call to a user function or a lambda binds its parameters and lowers
// its body (inlining), so the IR holds only arithmetic, field reads and folds.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "lang/ast.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/rewrite/expr.hpp"

namespace topocoll::lang::detail {

struct Val;
struct Closure;
struct NamedVal;
using Env = std::map<std::string, Val, std::less<>>;

struct Val {
  enum class Kind : std::uint8_t {
    scalar,   ///< e: a number, bool, symbol or cell-typed IR expression
    element,  ///< a pattern element (element): its cell and its value
    cell,     ///< e: a cell reference (self.(e.vi)); its fields are cell_field(e, ...)
    item,     ///< the cell a fold visits
    record,   ///< fields
    fusion,   ///< element + {fields}: the element's value with these fields set
    closure,  ///< closure
    self,     ///< self: the collection
  };
  Kind kind = Kind::scalar;
  rewrite::Expr e;
  int element = -1;
  // Not a vector of pair<string, Val>: instantiating the pair inside Val's own
  // definition asks whether Val is default-constructible before it is complete,
  // which clang (with libstdc++ 12) rejects.
  std::vector<NamedVal> fields;
  std::shared_ptr<const Closure> closure;
};

/// A record's field: its name and its value.
struct NamedVal {
  std::string name;
  Val value;
};

struct Closure {
  std::string name;  ///< for messages ("" for a lambda)
  std::vector<std::string> params;
  ast::ExprPtr body;
  std::shared_ptr<const Env> env;
  std::vector<Val> bound;  ///< arguments already applied (currying)
};

/// The names a rule's expressions see besides its local bindings.
struct RuleScope {
  std::vector<std::string> element_names;  ///< pattern elements or patch clauses, by index
  std::vector<std::string> element_types;  ///< their record types ("" untyped)
  std::set<std::string, std::less<>> parameters;
  std::string value_field = "value";
  std::string where;  ///< "transformation 'T', rule 2"
};

/// What lowering knows about the whole program.
struct ProgramScope {
  const Source* source = nullptr;
  std::map<std::string, const ast::Decl*, std::less<>> functions;
  std::map<std::string, Value, std::less<>> constants;
  std::map<std::string, const RecordType*, std::less<>> records;
  std::set<std::string, std::less<>> cell_fields;    ///< fields declared of type cell in some record
  std::set<std::string, std::less<>> runtime_names;  ///< transformations, patches, run-time globals
  std::vector<GbfType> gbfs;                         ///< declared so far
  /// The fixed fields of each `state` type (state Germ0 = Cell + {grow = 0}).
  std::map<std::string, std::vector<std::pair<std::string, Value>>, std::less<>> state_fields;
};

class ExprLowering {
 public:
  ExprLowering(const ProgramScope& program, const RuleScope& rule) : program_(program), rule_(rule) {}

  Val lower(const ast::ExprPtr& e, const Env& env);
  /// A Val used as a number, bool or symbol: an element or cell stands for its value field.
  rewrite::Expr scalar(const Val& v, const ast::ExprPtr& at);
  /// What a field or an accumulator stores for v: a cell reference for a cell or a
  /// visited cell, the value otherwise.
  rewrite::Expr stored(const Val& v, const ast::ExprPtr& at);
  [[noreturn]] void fail(Span span, const std::string& message) const;

 private:
  Val lower_node(const ast::ExprPtr& e, const Env& env);
  Val name(const ast::Expr& e, const Env& env);
  Val field(const Val& v, const ast::Expr& e);
  Val binary(const ast::Expr& e, const Env& env);
  Val compare(const ast::Expr& e, const Val& a, const Val& b);
  Val call(const ast::Expr& e, const Env& env);
  Val apply(const Val& f, std::vector<Val> args, const ast::Expr& at);
  Val builtin(const std::string& name, const std::vector<Val>& args, const ast::Expr& at);
  Val fold(rewrite::FoldOver over, const std::vector<Val>& args, const ast::Expr& at);
  Val choose(const rewrite::Expr& condition, const Val& yes, const Val& no, const ast::Expr& at);
  rewrite::Expr cell_of(const Val& v) const;  ///< null when v is not a cell
  /// Whether v's value is present (an element's value field, a field that is not a
  /// cell reference); null for other values.
  rewrite::Expr presence(const Val& v) const;
  bool is_cell(const Val& v) const;
  std::vector<std::string> visible_names(const Env& env) const;

  const ProgramScope& program_;
  const RuleScope& rule_;
  int inline_depth_ = 0;
  int lower_depth_ = 0;
  static constexpr int max_lower_depth = 1000;
};

/// Whether v is <undef> (the empty cell reference, or in a replacement an absent value).
bool is_undef(const Val& v);

/// A constant expression (numbers, bools, symbols, constants, arithmetic, sqrt...)
/// evaluated at compile time; SyntaxError on anything else or a division by zero.
Value constant_value(const ast::ExprPtr& e, const ProgramScope& program);
/// Whether e is a constant expression (no error thrown).
bool is_constant(const ast::ExprPtr& e, const ProgramScope& program);

/// An integer or real literal's value; SyntaxError when it does not fit (an int64,
/// a finite double).
Value literal_number(const ast::Expr& e, const Source& source);
/// a op b on int64 for + - * / mod; nullopt on overflow, division by zero and
/// other operators.
std::optional<std::int64_t> integer_arithmetic(std::string_view op, std::int64_t a, std::int64_t b);
/// a op b on float64 for + - * / mod and the comparisons (a double or a bool);
/// nullopt for other operators.
std::optional<Value> float_arithmetic(std::string_view op, double a, double b);
/// An engine error's text without the source location some carry ("[file:line] "
/// before it, " [src/...]" after it): the program's place replaces it.
std::string engine_message(const std::exception& e);

/// What lowering a refining right-hand side needs from the patch around it.
struct RefineContext {
  const Source& source;
  std::string where;  ///< "patch 'P'"
  /// A new cell's value (its {field = ...}), lowered in the patch's scope.
  std::function<std::vector<std::pair<std::string, rewrite::Expr>>(const ast::FreshCell&)> values;
};
/// Lowers a right-hand side of new cells that cut matched cells into parts
/// (lower_refine.cpp): appends the split operations and values to p.rhs.
void lower_refinement(const ast::PatchRule& r, rewrite::Patch& p, const RefineContext& cx);

/// A record-type test `T(x)`: the record's name called on one name.
struct TypeTest {
  std::string cell, type;
  Span span;
};
/// Takes the type tests off the top-level conjuncts of a guard (`x / Edge(x) && x.k
/// > 0`): they become the cells' record types, as `x:Edge` does, and the rest of the
/// guard is returned (null when nothing is left).
ast::ExprPtr take_type_tests(const ast::ExprPtr& guard, const ProgramScope& program,
                             std::vector<TypeTest>& tests);

rewrite::Transformation lower_transformation(const ast::Decl& d, const ProgramScope& program);
rewrite::Patch lower_patch(const ast::Decl& d, const ProgramScope& program);

}  // namespace topocoll::lang::detail
