#pragma once
// The edit protocol of Values, driven by Complex during a topology change: between
// begin_edit and finish_edit rows may be appended (provisional ids) and merged;
// finish_edit renumbers densely and remaps cell-reference fields. Not part of the
// public API (a user changes topology through Complex, which keeps values in step).
#include "topocoll/values/values.hpp"

namespace topocoll::detail {

struct ValuesEditAccess {
  static void begin_edit(Values& values);
  /// A new row for a cell split off `source`, filled by the split policies.
  static Index on_split(Values& values, int d, Index source);
  /// A new row for a cell created from nothing: every field absent.
  static Index on_create(Values& values, int d);
  /// Row `absorbed` merges into row `survivor` by the merge policies, then the hooks.
  static void on_merge(Values& values, int d, Index survivor, Index absorbed);
  /// new_to_old[d][i]: the old row of new cell i (-1: a new cell with no row, absent);
  /// old_to_new[d][r]: the new id of old row r, or of the cell it merged into; -1 if gone.
  static void finish_edit(Values& values, const Renumbering& new_to_old, const Renumbering& old_to_new);
  /// Ends an edit that changed no cell (its preconditions failed).
  static void abort_edit(Values& values);
  static bool editing(const Values& values) { return values.editing_; }
  /// Row counts per dimension (for builders and loaders).
  static void set_rows(Values& values, const Counts& rows);
};

}  // namespace topocoll::detail
