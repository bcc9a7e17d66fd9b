#pragma once
// MapBackend: views of the map. snapshot() reads every row off the map;
// view_after_ops() reads only the rows an edit changed and shares every other block
// of rows with the view before it. Included only by map_backend_2/3.cpp.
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

/// Which rows of the view an edit changed, by new id. A faces row changes when its
/// cell was touched, moved to another id, or names a cell that moved; a cofaces row
/// when its cell moved or was created, or a changed faces row names it (before or
/// after the edit). Every other row is the old one, with the same id and contents.
template <int D>
struct MapBackend<D>::OpsDerivation {
  const View& old;
  const Renaming& renaming;
  Counts n{};
  std::array<std::vector<Index>, 4> dirty;                 // faces rows (d >= 1) to read off the map
  std::array<std::vector<Renaming::Change>, 4> by_target;  // the changes by their new id

  OpsDerivation(const MapBackend& backend, const View& old_view, const Renaming& r)
      : old(old_view), renaming(r), n(backend.counts()) {
    // The cells whose rows may have changed: those the operations touched, those
    // that moved, those naming a cell that moved, those around a new cell.
    for (int d = 0; d <= D; ++d) {
      auto& t = by_target[static_cast<std::size_t>(d)];
      for (const Renaming::Change& c : renaming.changes(d))
        if (c.to >= 0) t.push_back(c);
      std::sort(t.begin(), t.end(), [](const auto& a, const auto& b) { return a.to < b.to; });
    }
    for (Dart x : backend.touched_) {
      if (!backend.m().is_dart_used(x)) continue;
      for (int d = 1; d <= D; ++d) dirty[static_cast<std::size_t>(d)].push_back(backend.cell_id(d, x));
    }
    // A moved 3-cell's sides were touched when it moved (move_ids_of): their
    // canonical side may have changed.
    for (int d = 0; d <= D; ++d)
      for (const Renaming::Change& c : renaming.changes(d)) {
        if (d >= 1 && c.to >= 0) dirty[static_cast<std::size_t>(d)].push_back(c.to);
        if (c.from < renaming.before()[static_cast<std::size_t>(d)] && d < D) rows_naming(d, c.from);
      }
    for (int d = 0; d < D; ++d) rows_around_new_cells(backend, d);
    for (int d = 1; d <= D; ++d) {
      auto& s = dirty[static_cast<std::size_t>(d)];
      std::sort(s.begin(), s.end());
      s.erase(std::unique(s.begin(), s.end()), s.end());
      s.erase(std::lower_bound(s.begin(), s.end(), static_cast<Index>(n[d])), s.end());
    }
  }

  /// A cell the edit created may lie beyond the touched darts: removing a 3-cell
  /// splits a vertex it pinched into two, and the new one's darts run through 3-cells
  /// the edit never touched. Every cell through its darts names it.
  void rows_around_new_cells(const MapBackend& backend, int d) {
    auto mark_cofaces = [&](Dart y) {
      for (int k = d + 1; k <= D; ++k) dirty[static_cast<std::size_t>(k)].push_back(backend.cell_id(k, y));
    };
    for (auto z = static_cast<Index>(old.count(d)); z < n[d]; ++z) around(backend, d, z, mark_cofaces);
    for (const Renaming::Change& c : renaming.changes(d))
      if (c.to >= 0 && c.from >= renaming.before()[static_cast<std::size_t>(d)] && c.to < old.count(d))
        around(backend, d, c.to, mark_cofaces);
  }
  template <class F>
  static void around(const MapBackend& backend, int d, Index z, F&& f) {
    on_dim(d, [&](auto i) {
      auto darts = backend.m().template darts_of_cell<i>(backend.dart_of_cell(d, z));
      for (auto it = darts.begin(); it != darts.end(); ++it) f(Dart(it));
    });
  }

  /// Marks the rows that name old d-cell `x` (its cofaces; for a vertex also the
  /// loops through its edges, which list it).
  void rows_naming(int d, Index x) {
    for (Index up : old.cofaces_of(d, static_cast<std::size_t>(x))) {
      const Index now = renaming(d + 1, up);
      if (now >= 0) dirty[static_cast<std::size_t>(d + 1)].push_back(now);
      if (d == 0 && D >= 2)
        for (Index face : old.cofaces_of(1, static_cast<std::size_t>(up)))
          if (const Index f = renaming(2, face); f >= 0) dirty[2].push_back(f);
    }
  }

  bool is_dirty(int d, Index x) const {
    const auto& s = dirty[static_cast<std::size_t>(d)];
    return std::binary_search(s.begin(), s.end(), x);
  }
  /// The old id of new d-cell x: -1 for a cell the edit created.
  Index old_id(int d, Index x) const {
    const CellId before = renaming.before()[static_cast<std::size_t>(d)];
    const auto& t = by_target[static_cast<std::size_t>(d)];
    const auto moved =
        std::lower_bound(t.begin(), t.end(), x, [](const Renaming::Change& c, Index v) { return c.to < v; });
    if (moved != t.end() && moved->to == x) return moved->from < before ? moved->from : -1;
    const auto changes = renaming.changes(d);
    const auto it = std::lower_bound(changes.begin(), changes.end(), x,
                                     [](const Renaming::Change& c, Index v) { return c.from < v; });
    if (it != changes.end() && it->from == x) return -1;  // its old cell moved or went: x is new
    return x < before ? x : -1;
  }
  /// Every new row at or above the old count must be among the dirty ones.
  bool covers_new_rows(int d) const {
    const auto& s = dirty[static_cast<std::size_t>(d)];
    const CellId before = old.count(d), now = n[d];
    if (now <= before) return true;
    const auto first = std::lower_bound(s.begin(), s.end(), static_cast<Index>(before));
    return s.end() - first == now - before;
  }
  std::size_t dirty_rows() const {
    std::size_t total = 0;
    for (const auto& s : dirty) total += s.size();
    return total;
  }
};

/// The new rows of the dirty d-cells (d >= 1) read off the map: faces (and, for
/// d = 2, loop vertices; for the top cells, signs).
template <int D>
struct MapBackend<D>::OpsRows {
  std::vector<Replacement> faces, loops;
  std::vector<typename BlockedRows<std::int8_t>::Replacement> signs;
};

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
bool MapBackend<D>::read_dirty_rows(int d, const std::vector<Index>& ids, OpsRows& out) const {
  std::vector<std::pair<Index, std::int8_t>> volume;
  std::vector<Dart> seen;
  for (Index id : ids) {
    const Dart x = dart_of_cell(d, id);
    const auto row = static_cast<std::size_t>(id);
    if (d == 1) {
      const Index a = vertex_id(x), b = vertex_id(m().template beta<1>(x));
      out.faces.push_back({row, {std::min(a, b), std::max(a, b)}});
    } else if (d == 2) {
      std::vector<Index> es, vs;
      std::vector<std::int8_t> sign;
      const Dart start = smallest_edge_dart(canonical_side(x));
      Dart y = start;
      do {
        const Index from = vertex_id(y), to = vertex_id(m().template beta<1>(y));
        es.push_back(edge_id(y));
        vs.push_back(from);
        sign.push_back(from < to ? 1 : -1);
        y = m().template beta<1>(y);
      } while (y != start);
      out.faces.push_back({row, std::move(es)});
      out.loops.push_back({row, std::move(vs)});
      if (D == 2) out.signs.push_back({row, std::move(sign)});
    } else {
      volume.clear();
      if (!read_volume_row(x, volume, seen)) return false;
      std::sort(volume.begin(), volume.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      std::vector<Index> faces;
      std::vector<std::int8_t> sign;
      for (const auto& [f, o] : volume) {
        if (!faces.empty() && faces.back() == f) return false;
        faces.push_back(f);
        sign.push_back(o);
      }
      out.faces.push_back({row, std::move(faces)});
      out.signs.push_back({row, std::move(sign)});
    }
  }
  return true;
}

/// The coface rows of the d-cells the edit changed: the rows `up` (the new faces
/// rows of the dirty (d+1)-cells) name, those the old rows of the dirty and removed
/// (d+1)-cells named, and those of moved and created d-cells; each rebuilt from the
/// old row's entries that are not dirty and the dirty cells naming it now.
template <int D>
auto MapBackend<D>::changed_cofaces(const OpsDerivation& from, int d,
                                    const std::vector<Replacement>& up) const -> std::vector<Replacement> {
  const CellId count = from.n[d];
  std::vector<std::pair<Index, Index>> listed;  // (d-cell, dirty (d+1)-cell naming it after the edit)
  std::vector<Index> rows;
  for (const auto& r : up)
    for (Index z : r.values) {
      listed.emplace_back(z, static_cast<Index>(r.row));
      rows.push_back(z);
    }
  auto old_faces_of = [&](Index old_cell) {
    for (Index z : from.old.faces_of(d + 1, static_cast<std::size_t>(old_cell)))
      if (const Index now = from.renaming(d, z); now >= 0) rows.push_back(now);
  };
  for (const auto& r : up)
    if (const Index o = from.old_id(d + 1, static_cast<Index>(r.row)); o >= 0) old_faces_of(o);
  const CellId before_up = from.renaming.before()[static_cast<std::size_t>(d + 1)];
  for (const Renaming::Change& c : from.renaming.changes(d + 1))
    if (c.to < 0 && c.from < before_up) old_faces_of(c.from);
  for (const Renaming::Change& c : from.renaming.changes(d))
    if (c.to >= 0) rows.push_back(c.to);
  for (auto z = static_cast<Index>(from.old.count(d)); z < count; ++z) rows.push_back(z);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  rows.erase(std::lower_bound(rows.begin(), rows.end(), static_cast<Index>(count)), rows.end());
  std::sort(listed.begin(), listed.end());

  std::vector<Replacement> out;
  out.reserve(rows.size());
  auto next = listed.begin();
  for (Index z : rows) {
    std::vector<Index> row;
    if (const Index o = from.old_id(d, z); o >= 0)
      for (Index x : from.old.cofaces_of(d, static_cast<std::size_t>(o)))
        if (const Index now = from.renaming(d + 1, x); now >= 0 && !from.is_dirty(d + 1, now))
          row.push_back(now);
    while (next != listed.end() && next->first < z) ++next;
    for (; next != listed.end() && next->first == z; ++next) row.push_back(next->second);
    std::sort(row.begin(), row.end());
    out.push_back({static_cast<std::size_t>(z), std::move(row)});
  }
  return out;
}

template <int D>
std::unique_ptr<View> MapBackend<D>::view_after_ops(std::shared_ptr<const View> old, const Renaming& renaming,
                                                    std::uint64_t version, double snapshot_above) const {
  if (old->counts() != renaming.before()) return nullptr;
  const OpsDerivation from(*this, *old, renaming);
  std::size_t rows = 0;
  for (int d = 0; d <= D; ++d) rows += static_cast<std::size_t>(from.n[d]);
  if (static_cast<double>(from.dirty_rows()) > snapshot_above * static_cast<double>(rows))
    return snapshot(version);
  // First every changed row, read while the old view is whole ...
  std::array<OpsRows, 4> changed;
  std::array<std::vector<Replacement>, 4> cofaces;
  for (int d = 1; d <= D; ++d) {
    auto& c = changed[static_cast<std::size_t>(d)];
    if (!from.covers_new_rows(d) || !read_dirty_rows(d, from.dirty[static_cast<std::size_t>(d)], c))
      return nullptr;
    cofaces[static_cast<std::size_t>(d - 1)] = changed_cofaces(from, d - 1, c.faces);
  }
  // ... then the new rows. A view no one else holds gives up its blocks instead of
  // sharing them (no reference counts to copy): the new view costs the blocks changed.
  View& taken = const_cast<View&>(*old);  // built non-const by snapshot or by this function
  const bool unique = old.use_count() == 1;
  auto next = [&](const auto& rows) {
    using Rows = std::decay_t<decltype(rows)>;
    return unique ? std::move(const_cast<Rows&>(rows)) : Rows(rows);
  };
  auto view = std::make_unique<View>(D, version);
  ViewAccess::set_counts(*view, from.n);
  for (int d = 1; d <= D; ++d) {
    const auto i = static_cast<std::size_t>(d);
    ViewAccess::set_coface_rows(*view, d - 1,
                                next(ViewAccess::coface_rows(taken, d - 1))
                                    .with(static_cast<std::size_t>(from.n[d - 1]), cofaces[i - 1]));
    ViewAccess::set_face_rows(
        *view, d,
        next(ViewAccess::face_rows(taken, d)).with(static_cast<std::size_t>(from.n[d]), changed[i].faces));
  }
  ViewAccess::set_loop_rows(
      *view, next(ViewAccess::loop_rows(taken)).with(static_cast<std::size_t>(from.n[2]), changed[2].loops));
  ViewAccess::set_sign_rows(
      *view, next(ViewAccess::sign_rows(taken)).with(static_cast<std::size_t>(from.n[D]), changed[D].signs));
  return view;
}

}  // namespace topocoll::detail
