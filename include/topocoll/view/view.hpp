#pragma once
// An immutable snapshot of a complex's incidence: the arrays that parallel matchers
// and kernels read. A view never touches the combinatorial map once built, so any
// number of threads may read it at once.
//
// Its relations are kept as blocked rows (BlockedRows): the view after an edit
// shares every block the edit did not touch with the view before it, and costs what
// the edit touched. The flat CSR form (faces(d), cofaces(d), loops(),
// top_orientation()) is assembled from the blocks on first use and cached, O(entries)
// once per view; the row accessors (faces_of, cofaces_of, loop_of, orientation_of)
// read the blocks directly, O(1), and never assemble anything.
//
// Canonical orders (the same after a save/load round trip):
//  - faces of an edge: its two vertices, smaller id first;
//  - faces of a 2-cell: its edges in cyclic order, starting at its smallest edge id,
//    turning as the 2-cell's own orientation (D = 2) or as seen from its lowest-id
//    coface (D = 3);
//  - faces of a 3-cell: its 2-cells in increasing id order;
//  - cofaces, incident cells and neighbours: increasing id order.
// A cell incident twice to another (a degenerate gluing) is listed twice in faces.
#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <utility>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/view/blocked_rows.hpp"
#include "topocoll/view/csr.hpp"

namespace topocoll {

namespace detail {
struct ViewAccess;
}  // namespace detail

class View {
 public:
  View(int dimension, std::uint64_t topology_version);

  int dimension() const { return dimension_; }
  std::uint64_t topology_version() const { return topology_version_; }
  CellId count(int d) const { return counts_[static_cast<std::size_t>(d)]; }
  const Counts& counts() const { return counts_; }

  /// (d-1)-cells on the boundary of each d-cell, d in 1..D.
  const Csr& faces(int d) const;
  /// (d+1)-cells having each d-cell as a face, d in 0..D-1.
  const Csr& cofaces(int d) const;
  /// The vertices of each 2-cell in loop order: entry i is where edge i of
  /// faces(2) starts (same offsets as faces(2)).
  const Csr& loops() const;
  /// The incidence signs of the top cells, one per entry of faces(D): for D = 3,
  /// +1 when the 3-cell sees the 2-cell's canonical loop turning its own way, -1
  /// when reversed; for D = 2, +1 when the 2-cell runs the edge from its first
  /// (smaller) vertex to its second. These are the signs of the boundary operator.
  std::span<const std::int8_t> top_orientation() const;

  /// One row of the relations above, read from the blocks: O(1), no flat array built.
  /// Preconditions (unchecked, as Csr::row): d and c in range.
  std::span<const Index> faces_of(int d, std::size_t c) const {
    return face_rows_[static_cast<std::size_t>(d)].row(c);
  }
  std::span<const Index> cofaces_of(int d, std::size_t c) const {
    return coface_rows_[static_cast<std::size_t>(d)].row(c);
  }
  std::span<const Index> loop_of(std::size_t c) const { return loop_rows_.row(c); }
  /// The signs of top cell c's faces, entry k for faces_of(D, c)[k].
  std::span<const std::int8_t> orientation_of(std::size_t c) const { return sign_rows_.row(c); }

  /// Calls visit(c, same) for every cell c whose faces(d) row (loop) this view does
  /// not share with `older`, a view it was derived from: `same` tells whether the
  /// row is in both with equal contents. A consumer that keeps what it built from
  /// `older` revisits only these cells. Cost: O(cells / 512) plus the unshared blocks.
  template <class Visit>
  void for_each_unshared_face_row(int d, const View& older, Visit&& visit) const {
    face_rows_[static_cast<std::size_t>(d)].for_each_unshared_row(
        older.face_rows_[static_cast<std::size_t>(d)], visit);
  }
  template <class Visit>
  void for_each_unshared_loop(const View& older, Visit&& visit) const {
    loop_rows_.for_each_unshared_row(older.loop_rows_, visit);
  }

  /// All `to`-cells incident to each `from`-cell (to < from: on its boundary;
  /// to > from: having it on theirs), distinct and sorted. Built on first use and
  /// cached: the first call composes the relations of the dimensions in between,
  /// O(their entries) with a sort per row; later calls are O(1).
  const Csr& incident(int from, int to) const;
  /// The p-neighbours of the n-cells (MGS): for p > n, n-cells on the boundary of a
  /// common p-cell; for p < n, n-cells sharing a p-cell on their boundary. Never
  /// the cell itself. Built on first use and cached; safe to call from any thread.
  /// Cost of the first call: O(sum over n-cells of the cells reached through their
  /// p-cells), a sort per row; later calls O(1).
  const Csr& neighbors(int n, int p) const;
  /// The stencil of neighbors(n, p) (see find_stencil); built on first use (after
  /// neighbors(n, p) itself) and cached.
  const Stencil& neighbor_stencil(int n, int p) const;

  /// Memory held by the arrays built so far, in bytes. Cost: O(cached relations).
  std::size_t bytes() const;

 private:
  // The backends fill a view through detail::ViewAccess (src/view/), the
  // library's own; a user only reads views.
  friend struct detail::ViewAccess;
  void check_dim(int d, int lo, int hi, const char* what) const;

  /// A flat form assembled on first use: readers after the first take the fast path
  /// (one atomic load).
  template <class T>
  struct Flat {
    mutable std::atomic<const T*> ready{nullptr};
    mutable std::unique_ptr<T> owned;
  };
  const Csr& flat(const BlockedRows<Index>& rows, const Flat<Csr>& cache) const;

  int dimension_;
  std::uint64_t topology_version_;
  Counts counts_{};
  std::array<BlockedRows<Index>, max_dimension + 1> face_rows_;
  std::array<BlockedRows<Index>, max_dimension + 1> coface_rows_;
  BlockedRows<Index> loop_rows_;
  BlockedRows<std::int8_t> sign_rows_;
  std::array<Flat<Csr>, max_dimension + 1> faces_flat_;
  std::array<Flat<Csr>, max_dimension + 1> cofaces_flat_;
  Flat<Csr> loops_flat_;
  Flat<std::vector<std::int8_t>> signs_flat_;

  mutable std::mutex cache_mutex_;
  mutable std::map<std::pair<int, int>, std::unique_ptr<Csr>> incident_cache_;
  mutable std::map<std::pair<int, int>, std::unique_ptr<Csr>> neighbor_cache_;
  mutable std::map<std::pair<int, int>, std::unique_ptr<Stencil>> stencil_cache_;
};

}  // namespace topocoll
