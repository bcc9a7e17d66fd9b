#pragma once
// MGS programs compiled to topocoll's rule and patch IR: one engine, two front
// ends. A `trans` becomes a rewrite::Transformation and a `patch` a rewrite::Patch,
// the same objects the Python builder and the catalogue (models::) make, so that a
// rule written as text and the same rule built in code compile to the same plan.
// User functions, `let` and lambdas are inlined into the rules' expressions at
// compile time (nothing is interpreted per cell); folds become IR folds.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "topocoll/lang/source.hpp"
#include "topocoll/rewrite/patch.hpp"
#include "topocoll/rewrite/transformation.hpp"
#include "topocoll/values/record.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::lang {

namespace ast {
struct Program;
}

/// A `state` type: a record type whose fields listed in `fixed` hold these values.
struct StateType {
  RecordType type;
  std::vector<std::pair<std::string, Value>> fixed;
};

/// A group-based field (`gbf G = <north, east; 6 north = 0>`) as topocoll builds it:
/// two generators, each free or cyclic (a grid of squares, a cylinder, a torus), or
/// three with one relation a + b = c (hexagons). Its positions are the 2-cells of
/// the complex G(n1, n2) builds; each carries its coordinates along the first two
/// generators as int64 fields named after them.
struct GbfType {
  std::string name;
  std::vector<std::string> generators;
  std::vector<int> period;  ///< per generator: 0 free, n for the relation n g = 0
  bool hexagonal = false;   ///< three generators, the third the sum of the first two
};

/// A compiled program: its declarations lowered, its phrases kept for running.
class Program {
 public:
  Program(Program&&) noexcept;
  Program& operator=(Program&&) noexcept;
  ~Program();

  const Source& source() const { return *source_; }
  /// `record` and `state` types in declaration order (states as their record type).
  const std::vector<RecordType>& record_types() const { return records_; }
  const std::vector<StateType>& states() const { return states_; }
  /// Declares the record types `complex` does not know yet, so that patterns
  /// typed e:Edge compile against it.
  void declare_record_types(Complex& complex) const;
  const std::vector<rewrite::Transformation>& transformations() const { return transformations_; }
  const std::vector<rewrite::Patch>& patches() const { return patches_; }
  /// `name := constant` globals.
  const std::map<std::string, Value>& globals() const { return globals_; }
  const std::vector<GbfType>& gbfs() const { return gbfs_; }
  const GbfType* gbf(std::string_view name) const;
  const rewrite::Transformation* transformation(std::string_view name) const;
  const rewrite::Patch* patch(std::string_view name) const;
  /// Every declared name, for "did you mean" suggestions.
  std::vector<std::string> names() const;
  /// A summary: the records, each transformation's rules as IR, each patch's clauses
  /// and operations (`topocoll check` prints it, with the plans once compiled).
  std::string describe() const;

  /// The number of phrases (declarations and expressions) of the program.
  std::size_t phrases() const;
  const ast::Program& syntax() const { return *syntax_; }

 private:
  friend Program compile(std::string text, std::string name);
  Program();
  std::shared_ptr<const Source> source_;
  std::unique_ptr<ast::Program> syntax_;
  std::vector<RecordType> records_;
  std::vector<StateType> states_;
  std::vector<rewrite::Transformation> transformations_;
  std::vector<rewrite::Patch> patches_;
  std::map<std::string, Value> globals_;
  std::vector<GbfType> gbfs_;
};

/// Parses, resolves, checks and lowers `text` (`name` names it in errors). Throws
/// SyntaxError at the first error, with file, line, column and a caret.
Program compile(std::string text, std::string name = "<string>");
/// compile() of a file's contents; IoError when it cannot be read.
Program load(const std::string& path);

}  // namespace topocoll::lang
