#pragma once
// topocoll::Renaming — what a topology change did to ids: only the cells whose id
// changed are listed, so following a few cells through an edit costs what the edit
// changed, not the size of the complex.
#include <array>
#include <span>
#include <utility>
#include <vector>

#include "topocoll/core/types.hpp"

namespace topocoll {

class Renaming {
 public:
  /// One changed id: `from` before the change, `to` after it (-1: the cell is gone).
  struct Change {
    Index from = 0, to = 0;
    friend bool operator==(const Change&, const Change&) = default;
  };

  Renaming() = default;
  /// The identity on a complex of `counts` cells.
  explicit Renaming(const Counts& counts) : before_(counts), after_(counts) {}
  /// `changes[d]` sorted by `from`, each id at most once. Throws ValueError otherwise.
  Renaming(const Counts& before, const Counts& after,
           std::array<std::vector<Change>, max_dimension + 1> changes);

  /// The id after the change of d-cell `id` before it (ids of cells created during
  /// an edit included): itself when unlisted, -1 when gone; merged cells give their
  /// survivor's id. Cost: O(log changes).
  Index operator()(int d, Index id) const;
  /// The changed ids of dimension d, by increasing `from`.
  std::span<const Change> changes(int d) const { return changes_[static_cast<std::size_t>(d)]; }
  /// Cells per dimension before and after the change (before: the complex's cells,
  /// not the provisional ids of cells an edit created).
  const Counts& before() const { return before_; }
  const Counts& after() const { return after_; }
  /// True when no id changed and no cell was added or removed.
  bool identity() const;
  /// The full table of dimension d: entry x is the new id of old cell x, for x below
  /// before()[d] (Renumbering's layout). Cost: O(cells of dimension d).
  std::vector<Index> table(int d) const;
  Renumbering tables() const;
  /// This change followed by `next` (whose ids before are this one's ids after).
  /// Cost: O(changes of both, times log).
  Renaming then(const Renaming& next) const;

 private:
  Counts before_{}, after_{};
  std::array<std::vector<Change>, max_dimension + 1> changes_;
};

}  // namespace topocoll
