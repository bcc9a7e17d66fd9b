#pragma once
// Canonical forms shared by the code that builds views (snapshots and derivations).
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "topocoll/view/csr.hpp"

namespace topocoll::detail {

/// Turns a 2-cell's loop (its edges and the vertices they start at) to start at its
/// smallest edge id, the canonical start.
inline void rotate_to_smallest(std::vector<Index>& edges, std::vector<Index>& vertices) {
  const auto k = std::min_element(edges.begin(), edges.end()) - edges.begin();
  std::rotate(edges.begin(), edges.begin() + k, edges.end());
  std::rotate(vertices.begin(), vertices.begin() + k, vertices.end());
}

/// The incidence signs of the 2-cells of a 2-complex, one per loop entry: +1 when the
/// loop runs the edge from its first (smaller) vertex to its second.
inline std::vector<std::int8_t> loop_signs(const Csr& edges, const Csr& loops, const Csr& loop_vertices) {
  std::vector<std::int8_t> sign(loops.indices.size());
  for (std::size_t k = 0; k < loops.indices.size(); ++k)
    sign[k] =
        edges.indices[2 * static_cast<std::size_t>(loops.indices[k])] == loop_vertices.indices[k] ? 1 : -1;
  return sign;
}

/// Appends a 3-cell's row of (2-cell, sign) pairs, sorted by 2-cell id, to `vols` and
/// `sign`; false if a 2-cell is listed twice (both its sides on the 3-cell), which
/// needs the map to say which side comes first.
inline bool push_volume_row(std::vector<std::pair<Index, std::int8_t>>& row, Csr& vols,
                            std::vector<std::int8_t>& sign, std::vector<Index>& scratch) {
  std::sort(row.begin(), row.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  scratch.clear();
  for (const auto& [s, o] : row) {
    if (!scratch.empty() && scratch.back() == s) return false;
    scratch.push_back(s);
    sign.push_back(o);
  }
  vols.push_row(scratch);
  return true;
}

}  // namespace topocoll::detail
