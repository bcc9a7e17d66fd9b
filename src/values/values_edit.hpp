#pragma once
// The edit protocol of Values, driven by Complex during a topology change: between
// begin_edit and finish_edit rows may be appended (provisional ids) and merged;
// finish_edit moves the last rows into the freed ones and remaps cell-reference
// fields; abort_edit drops the appended rows. Not part of the
// public API (a user changes topology through Complex, which keeps values in step).
#include <array>
#include <cstddef>
#include <utility>
#include <vector>

#include "topocoll/core/renaming.hpp"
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
  /// Ends the edit: moves[d] lists (from, to) row moves into freed rows, after which
  /// dimension d keeps its first counts[d] rows; cell-reference fields follow
  /// `renaming`. Cost: the moved rows, plus a pass over the cell-reference fields of
  /// dimensions whose ids changed.
  static void finish_edit(Values& values, const std::array<std::vector<std::pair<Index, Index>>, 4>& moves,
                          const Counts& counts, const Renaming& renaming);
  /// Ends an edit that is undone: rows above `rows` are dropped (the caller puts
  /// back the rows it saved).
  static void abort_edit(Values& values, const Counts& rows);

  /// One row of every field of a dimension, as it was (for undoing an edit).
  struct SavedRow {
    int dim = 0;
    Index row = 0;
    std::vector<std::byte> bytes;
    std::vector<std::uint8_t> present;
  };
  static SavedRow save_row(const Values& values, int d, Index row);
  static void restore_row(Values& values, const SavedRow& saved);
  static bool editing(const Values& values) { return values.editing_; }
  /// Row counts per dimension (for builders and loaders).
  static void set_rows(Values& values, const Counts& rows);
};

}  // namespace topocoll::detail
