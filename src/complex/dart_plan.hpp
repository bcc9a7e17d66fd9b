#pragma once
// From incidence to darts, without CGAL: checks an IncidenceData, orients its top
// cells consistently, and describes the darts of each top cell in turn so that a
// map backend can create and link them while streaming (no per-dart table is ever
// held, which keeps a 10^6-cube build within memory).
//
// A "side" is a 2-cell as seen from one top cell: in 2D each 2-cell is one side; in
// 3D side s is entry s of faces[3] (3-cell c, 2-cell f). Each side turns along its
// 2-cell's stored loop or against it (flip).
#include <cstdint>
#include <functional>
#include <vector>

#include "topocoll/complex/incidence.hpp"

namespace topocoll::detail {

/// The darts of one top cell: a 3-cell (D = 3) or a 2-cell (D = 2).
struct TopCellDarts {
  Index top = 0;
  std::vector<Index> vertex;           // origin vertex of each dart
  std::vector<Index> edge;             // edge of each dart
  std::vector<Index> face;             // 2-cell of each dart
  std::vector<Index> stored_position;  // position of the dart's edge in its 2-cell's stored loop
  std::vector<std::uint8_t> flipped;   // 1 if the dart's side turns against the stored loop
  std::vector<Index> beta1;            // local index of the next dart around its 2-cell
  std::vector<Index> beta2;            // D = 3: local index of the dart across the edge inside this 3-cell
  std::vector<Index> sides;            // local index where each side begins, then the dart count
};

class DartPlan {
 public:
  /// Validates and orients; throws ValueError / TopologyError naming the cell.
  explicit DartPlan(const IncidenceData& incidence);

  std::int64_t total_darts() const { return total_darts_; }
  /// The loop vertices of 2-cell f: entry i is where edge i of its stored loop starts.
  void loop_vertices(Index f, std::vector<Index>& out) const;
  /// Calls `emit` for every top cell in increasing id order.
  void for_each_top_cell(const std::function<void(const TopCellDarts&)>& emit) const;

 private:
  void check_ranges() const;
  void check_purity() const;
  void orient();
  /// Every vertex (and, in 3D, edge) has one connected star of top cells.
  void check_stars() const;

  const IncidenceData& in_;
  int dim_;
  std::vector<std::uint8_t> flip_;  // per side
  std::int64_t total_darts_ = 0;
};

}  // namespace topocoll::detail
