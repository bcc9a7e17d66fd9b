#pragma once
// Filling a View: for the backends and derivations that build one (snapshots,
// view_after_identification, view_after_ops). Not part of the public API: a user
// only reads views.
//
// Two ways in: a builder fills the flat arrays (faces, loops, top_orientation) and
// calls finish(), which derives the cofaces and the blocked rows; a derivation from
// an older view sets the blocked rows themselves (set_*), sharing the old blocks.
#include "topocoll/view/view.hpp"

namespace topocoll::detail {

struct ViewAccess {
  static void set_counts(View& view, const Counts& counts) { view.counts_ = counts; }
  static Csr& faces(View& view, int d) { return staged(view.faces_flat_[static_cast<std::size_t>(d)]); }
  static Csr& loops(View& view) { return staged(view.loops_flat_); }
  static std::vector<std::int8_t>& top_orientation(View& view) { return staged(view.signs_flat_); }
  /// Derives the cofaces from the faces and the blocked rows from the flat arrays;
  /// called once the faces are filled.
  static void finish(View& view);

  static const BlockedRows<Index>& face_rows(const View& view, int d) {
    return view.face_rows_[static_cast<std::size_t>(d)];
  }
  static const BlockedRows<Index>& coface_rows(const View& view, int d) {
    return view.coface_rows_[static_cast<std::size_t>(d)];
  }
  static const BlockedRows<Index>& loop_rows(const View& view) { return view.loop_rows_; }
  static const BlockedRows<std::int8_t>& sign_rows(const View& view) { return view.sign_rows_; }
  static void set_face_rows(View& view, int d, BlockedRows<Index> rows) {
    view.face_rows_[static_cast<std::size_t>(d)] = std::move(rows);
  }
  static void set_coface_rows(View& view, int d, BlockedRows<Index> rows) {
    view.coface_rows_[static_cast<std::size_t>(d)] = std::move(rows);
  }
  static void set_loop_rows(View& view, BlockedRows<Index> rows) { view.loop_rows_ = std::move(rows); }
  static void set_sign_rows(View& view, BlockedRows<std::int8_t> rows) { view.sign_rows_ = std::move(rows); }

 private:
  template <class T>
  static T& staged(View::Flat<T>& flat) {
    if (!flat.owned) flat.owned = std::make_unique<T>();
    return *flat.owned;
  }
};

}  // namespace topocoll::detail
