#pragma once
// A transformation compiled against a complex: names resolved to fields, types
// checked, each pattern turned into a matching plan, every expression into a
// columnar program. Errors name the transformation, the rule and the element.
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/rewrite/transformation.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::rewrite {

namespace detail {
struct CompiledRule;
struct Program;
}  // namespace detail

/// The matches of one rule, each a path of cells. Without repeated elements, match m
/// is cells[m E .. (m+1) E), one cell per element. With them (variable()), match m
/// is cells[offsets[m] .. offsets[m+1]) and its element k spans
/// cells[bounds[m (E+1) + k] .. bounds[m (E+1) + k + 1]).
struct MatchSet {
  int elements = 0;  ///< E
  std::vector<Index> cells;
  std::vector<std::int64_t> offsets;  ///< empty unless variable()
  std::vector<std::int64_t> bounds;   ///< empty unless variable()
  /// When > 0, the matches are the single cells 0 .. every_cell - 1 (a rule that
  /// every cell passes), and `cells` is empty: see all_cells().
  std::size_t every_cell = 0;
  bool variable() const { return !offsets.empty(); }
  /// The cells of all matches, one after the other.
  std::span<const Index> all_cells() const;
  std::size_t size() const;
  /// The cells of match m, in path order.
  std::span<const Index> match(std::size_t m) const;
  /// The cells of element k in match m (one, or a repeated element's run).
  std::span<const Index> element(std::size_t m, int k) const;
  void append(const MatchSet& other);
};

class CompiledTransformation {
 public:
  /// Compiles against the fields `complex` has now, adding the fields the
  /// replacements create (absent on every cell until written; see created_fields()),
  /// so that a transformation compiled next can read them, as integration reads the
  /// forces update_spring writes. The result applies to any complex that has these
  /// fields (symbols are looked up by name in each complex's table). Throws ValueError
  /// (or KeyError, TypeError) naming the rule and element, with no field
  /// added: a replacement whose length differs from its pattern's, an unknown
  /// field, parameter or record type, a type mismatch, a fold over a dimension that
  /// does not exist, a neighbourhood p invalid for n.
  CompiledTransformation(const Transformation& transformation, Complex& complex);
  ~CompiledTransformation();
  CompiledTransformation(CompiledTransformation&&) noexcept;
  CompiledTransformation& operator=(CompiledTransformation&&) noexcept;

  const Transformation& source() const { return source_; }
  std::size_t rules() const;
  /// The plan of every rule: the anchor and why, the order of extension, the tests.
  std::string explain() const;

  /// The fields that the replacements create (the complex lacked them when this was
  /// compiled), as (name, type), on dimension n.
  const std::vector<std::pair<std::string, FieldType>>& created_fields() const { return created_; }

  /// The matches of rule `rule` among the cells not `consumed` (one byte per
  /// n-cell; empty: none consumed), with parameter values `params` (by name,
  /// overriding the defaults). Runs on `threads` threads; the result does not
  /// depend on their number.
  MatchSet match(Complex& complex, std::size_t rule, std::span<const std::uint8_t> consumed,
                 const std::map<std::string, Value>& params, int threads) const;

  const detail::CompiledRule& rule(std::size_t r) const;
  const detail::Program& program() const { return *program_; }

 private:
  Transformation source_;
  std::unique_ptr<detail::Program> program_;
  std::vector<std::unique_ptr<detail::CompiledRule>> rules_;
  std::vector<std::pair<std::string, FieldType>> created_;
};

}  // namespace topocoll::rewrite
