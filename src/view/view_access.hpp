#pragma once
// Filling a View: for the backends and derivations that build one (snapshots,
// view_after_identification, view_after_ops). Not part of the public API: a user
// only reads views.
#include "topocoll/view/view.hpp"

namespace topocoll::detail {

struct ViewAccess {
  static void set_counts(View& view, const Counts& counts) { view.counts_ = counts; }
  static Csr& faces(View& view, int d) { return view.faces_[static_cast<std::size_t>(d)]; }
  static Csr& loops(View& view) { return view.loops_; }
  static std::vector<std::int8_t>& top_orientation(View& view) { return view.top_orientation_; }
  /// Derives the cofaces from the faces; called once the faces are filled.
  static void finish(View& view);
};

}  // namespace topocoll::detail
