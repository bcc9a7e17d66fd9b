#pragma once
// MapBackend: views of the map. snapshot() reads every row off the map;
// view_after_ops() reads only the rows of the cells local operations touched and
// renames the others from the view before them. Included only by map_backend_2/3.cpp.
#include <algorithm>

#include "complex/map_backend.hpp"
#include "view/loops.hpp"
#include "view/view_access.hpp"

namespace topocoll::detail {

// -- snapshot ----------------------------------------------------------------------

template <int D>
void MapBackend<D>::snapshot_edges(const std::vector<Dart>& edge_darts, Csr& edges) const {
  edges.offsets.resize(edge_darts.size() + 1);
  edges.indices.resize(2 * edge_darts.size());
  for (std::size_t e = 0; e < edge_darts.size(); ++e) {
    const Index a = vertex_id(edge_darts[e]);
    const Index b = vertex_id(m().template beta<1>(edge_darts[e]));
    edges.offsets[e + 1] = static_cast<std::int64_t>(2 * (e + 1));
    edges.indices[2 * e] = std::min(a, b);
    edges.indices[2 * e + 1] = std::max(a, b);
  }
}

/// 2-cells: the loop as seen from the lowest-id side, from the smallest edge id.
template <int D>
void MapBackend<D>::snapshot_loops(const std::vector<Dart>& face_darts, Csr& loops,
                                   Csr& loop_vertices) const {
  std::vector<Dart> start(face_darts.size());
  loops.offsets.assign(face_darts.size() + 1, 0);
  for (std::size_t f = 0; f < face_darts.size(); ++f) {
    // One pass finds the start and the size.
    const Dart d = canonical_side(face_darts[f]);
    Dart best = d, x = d;
    std::int64_t size = 0;
    do {
      if (edge_id(x) < edge_id(best)) best = x;
      ++size;
      x = m().template beta<1>(x);
    } while (x != d);
    start[f] = best;
    loops.offsets[f + 1] = loops.offsets[f] + size;
  }
  loops.indices.resize(static_cast<std::size_t>(loops.offsets.back()));
  loop_vertices.offsets = loops.offsets;
  loop_vertices.indices.resize(loops.indices.size());
  for (std::size_t f = 0; f < face_darts.size(); ++f) {
    auto k = static_cast<std::size_t>(loops.offsets[f]);
    Dart x = start[f];
    do {
      loops.indices[k] = edge_id(x);
      loop_vertices.indices[k] = vertex_id(x);
      ++k;
      x = m().template beta<1>(x);
    } while (x != start[f]);
  }
}

/// 3-cells: their 2-cells by increasing id, +1 on the canonical side.
template <int D>
void MapBackend<D>::snapshot_volumes(const std::vector<Dart>& face_darts, CellId volumes, Csr& vols,
                                     std::vector<std::int8_t>& sign) const {
  vols.offsets.assign(static_cast<std::size_t>(volumes) + 1, 0);
  for (std::size_t f = 0; f < face_darts.size(); ++f) {
    ++vols.offsets[static_cast<std::size_t>(volume_id(face_darts[f])) + 1];
    if (!m().template is_free<3>(face_darts[f]))
      ++vols.offsets[static_cast<std::size_t>(volume_id(m().template beta<3>(face_darts[f]))) + 1];
  }
  for (std::size_t c = 0; c < static_cast<std::size_t>(volumes); ++c) vols.offsets[c + 1] += vols.offsets[c];
  vols.indices.resize(static_cast<std::size_t>(vols.offsets.back()));
  sign.resize(vols.indices.size());
  std::vector<std::int64_t> cursor(vols.offsets.begin(), vols.offsets.end() - 1);
  // 2-cells are visited by increasing id, so every row comes out sorted; a
  // 2-cell with both sides on one 3-cell is listed twice, canonical side first.
  for (std::size_t f = 0; f < face_darts.size(); ++f) {
    const Dart canonical = canonical_side(face_darts[f]);
    auto put = [&](Dart side, std::int8_t s) {
      const auto k = static_cast<std::size_t>(cursor[static_cast<std::size_t>(volume_id(side))]++);
      vols.indices[k] = static_cast<Index>(f);
      sign[k] = s;
    };
    put(canonical, 1);
    if (!m().template is_free<3>(canonical)) put(m().template beta<3>(canonical), -1);
  }
}

template <int D>
std::unique_ptr<View> MapBackend<D>::snapshot(std::uint64_t version) const {
  auto view = std::make_unique<View>(D, version);
  const Counts n = counts();
  ViewAccess::set_counts(*view, n);
  const auto face_darts = darts_by_id<2>(n[2]);
  Csr& edges = ViewAccess::faces(*view, 1);
  Csr& loops = ViewAccess::faces(*view, 2);
  Csr& loop_vertices = ViewAccess::loops(*view);
  snapshot_edges(darts_by_id<1>(n[1]), edges);
  snapshot_loops(face_darts, loops, loop_vertices);
  auto& sign = ViewAccess::top_orientation(*view);
  if constexpr (D == 3) {
    snapshot_volumes(face_darts, n[3], ViewAccess::faces(*view, 3), sign);
  } else {
    // The incidence sign of (2-cell, edge): +1 when the loop runs the edge from
    // its first (smaller) vertex to its second.
    sign = loop_signs(edges, loops, loop_vertices);
  }
  ViewAccess::finish(*view);
  return view;
}

// -- view_after_ops ----------------------------------------------------------------

/// Where each row of the view after the local operations comes from: a dart of
/// every touched cell (its row is read off the map), else the one old cell it is a
/// renaming of (its row is the old row, renamed).
template <int D>
struct MapBackend<D>::OpsDerivation {
  const View& old;
  const Renumbering& old_to_new;
  Counts n{};
  std::array<std::vector<Dart>, 4> at;  // a dart of every touched cell, by its (renumbered) id
  Renumbering from;                     // the old id of each untouched cell (-1 none, -2 several)

  OpsDerivation(const MapBackend& backend, const View& old_view, const Renumbering& renumbering)
      : old(old_view), old_to_new(renumbering), n(backend.counts()) {
    for (int d = 1; d <= D; ++d)
      at[static_cast<std::size_t>(d)].assign(static_cast<std::size_t>(n[d]), Map::null_handle);
    for (Dart x : backend.touched_) {
      if (!backend.m().is_dart_used(x)) continue;
      for (int d = 1; d <= D; ++d)
        at[static_cast<std::size_t>(d)][static_cast<std::size_t>(backend.cell_id(d, x))] = x;
    }
    for (int d = 0; d <= D; ++d) {
      auto& f = from[static_cast<std::size_t>(d)];
      f.assign(static_cast<std::size_t>(n[d]), -1);
      const auto& map = old_to_new[static_cast<std::size_t>(d)];
      for (std::size_t x = 0; x < map.size() && static_cast<CellId>(x) < old.count(d); ++x)
        if (map[x] >= 0)
          f[static_cast<std::size_t>(map[x])] =
              f[static_cast<std::size_t>(map[x])] == -1 ? static_cast<Index>(x) : -2;
    }
  }

  Dart touched(int d, std::size_t id) const { return at[static_cast<std::size_t>(d)][id]; }
  /// The old row an untouched cell renames, or -1 if it renames none or several.
  Index old_row(int d, std::size_t id) const {
    const Index r = from[static_cast<std::size_t>(d)][id];
    return r < 0 ? -1 : r;
  }
  /// The new id of old d-cell x; false if it has none.
  bool renamed(int d, Index x, Index& out) const {
    const auto& map = old_to_new[static_cast<std::size_t>(d)];
    if (x < 0 || static_cast<std::size_t>(x) >= map.size() || map[static_cast<std::size_t>(x)] < 0)
      return false;
    out = map[static_cast<std::size_t>(x)];
    return true;
  }
};

template <int D>
bool MapBackend<D>::derive_edges(const OpsDerivation& from, Csr& edges) const {
  const auto count = static_cast<std::size_t>(from.n[1]);
  edges.offsets.resize(count + 1);
  edges.indices.resize(2 * count);
  for (std::size_t e = 0; e < count; ++e) {
    Index a = 0, b = 0;
    if (const Dart x = from.touched(1, e); x != Map::null_handle) {
      a = vertex_id(x);
      b = vertex_id(m().template beta<1>(x));
    } else {
      const Index r = from.old_row(1, e);
      if (r < 0) return false;
      const auto row = from.old.faces(1).row(static_cast<std::size_t>(r));
      if (!from.renamed(0, row[0], a) || !from.renamed(0, row[1], b)) return false;
    }
    edges.offsets[e + 1] = static_cast<std::int64_t>(2 * (e + 1));
    edges.indices[2 * e] = std::min(a, b);
    edges.indices[2 * e + 1] = std::max(a, b);
  }
  return true;
}

template <int D>
bool MapBackend<D>::derive_loops(const OpsDerivation& from, Csr& loops, Csr& loop_vertices) const {
  loops.offsets.assign(1, 0);
  loop_vertices.offsets.assign(1, 0);
  std::vector<Index> es, vs;
  for (std::size_t f = 0; f < static_cast<std::size_t>(from.n[2]); ++f) {
    es.clear();
    vs.clear();
    if (const Dart x = from.touched(2, f); x != Map::null_handle) {
      const Dart start = smallest_edge_dart(canonical_side(x));
      Dart y = start;
      do {
        es.push_back(edge_id(y));
        vs.push_back(vertex_id(y));
        y = m().template beta<1>(y);
      } while (y != start);
    } else {
      const Index r = from.old_row(2, f);
      if (r < 0) return false;
      const auto re = from.old.faces(2).row(static_cast<std::size_t>(r));
      const auto rv = from.old.loops().row(static_cast<std::size_t>(r));
      es.resize(re.size());
      vs.resize(rv.size());
      for (std::size_t k = 0; k < re.size(); ++k)
        if (!from.renamed(1, re[k], es[k]) || !from.renamed(0, rv[k], vs[k])) return false;
      rotate_to_smallest(es, vs);
    }
    loops.push_row(es);
    loop_vertices.push_row(vs);
  }
  return true;
}

/// The (2-cell, sign) row of the 3-cell of dart x, read off the map: each side of a
/// 2-cell on it once, +1 if it is the canonical side; false if a 2-cell has both
/// sides on it.
template <int D>
bool MapBackend<D>::read_volume_row(Dart x, std::vector<std::pair<Index, std::int8_t>>& row,
                                    std::vector<Dart>& seen) const {
  seen.clear();
  for (auto it = m().template darts_of_cell<D>(x).begin(); it != m().template darts_of_cell<D>(x).end();
       ++it) {
    const Dart y = it;
    if (std::find(seen.begin(), seen.end(), y) != seen.end()) continue;
    for (Dart z : loop(y)) seen.push_back(z);
    if (!m().template is_free<D>(y) && volume_id(m().template beta<D>(y)) == volume_id(y)) return false;
    row.emplace_back(face_id(y), static_cast<std::int8_t>(canonical_side(y) == y ? 1 : -1));
  }
  return true;
}

template <int D>
bool MapBackend<D>::derive_volumes(const OpsDerivation& from, Csr& vols,
                                   std::vector<std::int8_t>& sign) const {
  vols.offsets.assign(1, 0);
  const auto old_sign = from.old.top_orientation();
  std::vector<std::pair<Index, std::int8_t>> row;
  std::vector<Index> ids;
  std::vector<Dart> seen;
  for (std::size_t c = 0; c < static_cast<std::size_t>(from.n[3]); ++c) {
    row.clear();
    if (const Dart x = from.touched(3, c); x != Map::null_handle) {
      if (!read_volume_row(x, row, seen)) return false;
    } else {
      const Index r = from.old_row(3, c);
      if (r < 0) return false;
      const auto faces = from.old.faces(3).row(static_cast<std::size_t>(r));
      const auto begin = static_cast<std::size_t>(from.old.faces(3).offsets[static_cast<std::size_t>(r)]);
      for (std::size_t k = 0; k < faces.size(); ++k) {
        Index s = 0;
        if (!from.renamed(2, faces[k], s)) return false;
        row.emplace_back(s, old_sign[begin + k]);
      }
    }
    if (!push_volume_row(row, vols, sign, ids)) return false;
  }
  return true;
}

template <int D>
std::unique_ptr<View> MapBackend<D>::view_after_ops(const View& old, const Renumbering& old_to_new,
                                                    std::uint64_t version) const {
  const OpsDerivation from(*this, old, old_to_new);
  auto view = std::make_unique<View>(D, version);
  ViewAccess::set_counts(*view, from.n);
  Csr& edges = ViewAccess::faces(*view, 1);
  Csr& loops = ViewAccess::faces(*view, 2);
  Csr& loop_vertices = ViewAccess::loops(*view);
  if (!derive_edges(from, edges) || !derive_loops(from, loops, loop_vertices)) return nullptr;
  auto& sign = ViewAccess::top_orientation(*view);
  if constexpr (D == 3) {
    if (!derive_volumes(from, ViewAccess::faces(*view, 3), sign)) return nullptr;
  } else {
    sign = loop_signs(edges, loops, loop_vertices);
  }
  ViewAccess::finish(*view);
  return view;
}

}  // namespace topocoll::detail
