#pragma once
// A patch compiled against a complex: clauses resolved, dimensions and lists
// checked, expressions compiled, and the search plan it will follow. Errors name the
// patch and the clause or operation.
#include <memory>
#include <string>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/rewrite/patch.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::rewrite {

namespace detail {
struct CompiledPatchData;
}

/// The matches of a patch: match m binds clause k to cells[m * clauses + k].
struct PatchMatches {
  int clauses = 0;
  std::vector<Index> cells;
  std::size_t size() const { return clauses > 0 ? cells.size() / static_cast<std::size_t>(clauses) : 0; }
  std::span<const Index> match(std::size_t m) const {
    return {cells.data() + m * static_cast<std::size_t>(clauses), static_cast<std::size_t>(clauses)};
  }
};

class CompiledPatch {
 public:
  /// Throws ValueError/KeyError/TypeError naming the clause or operation: a name
  /// that no clause binds, incompatible dimensions in `<` or in a faces, vertices or
  /// cofaces list, list lengths that disagree, a right-hand side whose lists are
  /// inconsistent (merging cells of different sizes, a polygon of fewer than three
  /// vertices), an unknown field, a type mismatch.
  CompiledPatch(const Patch& patch, Complex& complex);
  ~CompiledPatch();
  CompiledPatch(CompiledPatch&&) noexcept;
  CompiledPatch& operator=(CompiledPatch&&) noexcept;

  const Patch& source() const { return source_; }
  /// The search plan (chosen again at each step from the candidates' counts; this
  /// shows it for the complex as it is now), then the operations.
  std::string explain(Complex& complex) const;

  /// Every match, in a deterministic order (by anchor cell), on `threads` threads.
  PatchMatches match(Complex& complex, const std::map<std::string, Value>& params, int threads) const;

  const detail::CompiledPatchData& data() const { return *data_; }

 private:
  Patch source_;
  std::unique_ptr<detail::CompiledPatchData> data_;
};

}  // namespace topocoll::rewrite
