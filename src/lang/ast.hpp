#pragma once
// The syntax tree of an MGS program, every node with its span. The parser builds
// it; name resolution, type checking and lowering read it.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "topocoll/lang/source.hpp"

namespace topocoll::lang::ast {

struct Expr;
using ExprPtr = std::shared_ptr<const Expr>;

struct Binding {
  std::string name;
  Span span;
  ExprPtr value;
};

/// `name = value` in a record literal, an option list or a call's options; a bare
/// `name` (an option declared without default, `[*]`) has no value.
struct Field {
  std::string name;
  Span span;
  ExprPtr value;
};

struct Expr {
  enum class Kind : std::uint8_t {
    integer,
    real,
    boolean,
    string,
    symbol,   ///< `name / 'name
    undef,    ///< <undef>
    name,     ///< a variable, function, transformation or builtin
    self,     ///< self
    record,   ///< { a = e, ... }            fields
    tuple,    ///< (a, b, ...)               args
    unary,    ///< op args[0]                text: "-", "!", "not"
    binary,   ///< args[0] op args[1]        text: the operator
    call,     ///< args[0](args[1..])
    options,  ///< args[0][fields]           T[iter=10], T[*]
    field,    ///< args[0].text
    at,       ///< self.(args[0])            args: {self or collection, cell}
    let,      ///< let bindings in args[0]
    if_,      ///< if args[0] then args[1] else args[2] fi
    lambda,   ///< fun params -> args[0], \params.args[0]
  };
  Kind kind = Kind::integer;
  Span span;
  std::string text;  ///< name, operator, field name, string or symbol text, number text
  std::vector<ExprPtr> args;
  std::vector<Field> fields;
  std::vector<Binding> bindings;
  std::vector<std::string> params;
  bool star = false;  ///< options: [*]
  int depth = 1;      ///< of the tree below this node (the parser caps it)
};

/// One element of a path pattern: `x`, `x:Type`, `'sym`, `x / guard`, `x+ as X`.
struct PatternElement {
  Span span;
  std::string name;  ///< variable ("" when the element is a literal)
  std::string type;  ///< x:Type
  std::optional<std::string> symbol;
  ExprPtr literal;  ///< 0, "|", <undef>
  std::vector<ExprPtr> guards;
  char repeat = 0;        ///< '+', '*' or 0
  std::string alias;      ///< as X
  std::string direction;  ///< |dir> before this element (GBF); "" for ","
};

struct PathRule {
  Span span;
  std::string name;  ///< Name = pattern => ... (optional)
  std::vector<PatternElement> pattern;
  std::vector<ExprPtr> guards;       ///< / guards written after the whole pattern apply to the last element
  std::vector<ExprPtr> replacement;  ///< one per element (the comma-separated right-hand side)
  ExprPtr rate;                      ///< {rate = e} (topocoll extension); null: 1
};

struct ClauseAttr {
  enum class Kind : std::uint8_t { dim, faces, cofaces, type, test };
  Kind kind = Kind::dim;
  Span span;
  int dim = 0;
  std::vector<std::string> names;
  std::vector<Span> name_spans;
  std::string type;
  ExprPtr test;
};

struct PatchClause {
  Span span;
  std::string name;
  bool keep = false;
  std::vector<ClauseAttr> attrs;
};

/// `a < b` (a is a face of b), with the spans of both names.
struct PatchIncidence {
  std::string lower, upper;
  Span span;
};

struct CellSeq {
  Span span;
  std::vector<std::string> names;  ///< fresh cells (`x) and matched ones (x)
  std::vector<bool> fresh;
  std::vector<ExprPtr> appended;  ///< @ unmatched_cofaces(a, b), cofaces(a, b)
  ExprPtr whole;                  ///< cofaces = cofaces(f1, f2): no literal list
};

struct FreshCell {
  Span span;
  std::string name;
  bool fresh = true;  ///< `name (a new cell) or name (a matched cell given a value)
  std::optional<int> dim;
  std::optional<CellSeq> faces, cofaces;
  ExprPtr value;
};

struct PatchRule {
  Span span;
  std::vector<PatchClause> clauses;
  std::vector<PatchIncidence> incidences;
  std::vector<ExprPtr> guards;
  std::vector<FreshCell> rhs;
};

struct Decl {
  enum class Kind : std::uint8_t { record, state, global, fun, trans, patch, gbf, expr };
  Kind kind = Kind::expr;
  Span span, name_span;
  std::string name;
  // record / state: the parts fused, each a type name or a field list.
  struct TypePart {
    std::string type;                                         ///< a named type, or ""
    std::vector<std::pair<std::string, std::string>> fields;  ///< name, type name ("" untyped)
    std::vector<Field> fixed;                                 ///< state fields with a value
    std::vector<Span> spans;
  };
  std::vector<TypePart> parts;
  // fun
  std::vector<std::string> params;
  ExprPtr body;  ///< fun body, global value, expression phrase
  // trans / patch
  int n = -1, p = -1;
  std::vector<Field> options;
  std::vector<PathRule> rules;
  std::vector<PatchRule> patch_rules;
  // gbf
  std::vector<std::string> generators;
  std::vector<std::vector<std::pair<std::string, int>>> relations;  ///< sum of coef * gen = 0
};

struct Program {
  std::shared_ptr<const Source> source;
  std::vector<Decl> decls;
};

}  // namespace topocoll::lang::ast
