// Deriving the view after sewing from the one before (see identified.hpp).
#include "view/identified.hpp"

#include <algorithm>

#include "view/loops.hpp"
#include "view/view_access.hpp"

namespace topocoll::detail {

namespace {

/// The old cells of each new one, per dimension: one, or two identified into it.
using OldCells = std::array<std::vector<std::array<Index, 2>>, 4>;

/// False unless the renumbering is an identification only: every new cell has one
/// or two old ones, nothing made or removed.
bool old_cells_of_new(const View& old, const Renumbering& old_to_new, const Counts& counts, OldCells& olds) {
  for (int d = 0; d <= old.dimension(); ++d) {
    const auto& map = old_to_new[static_cast<std::size_t>(d)];
    if (static_cast<CellId>(map.size()) != old.count(d)) return false;
    auto& o = olds[static_cast<std::size_t>(d)];
    o.assign(static_cast<std::size_t>(counts[d]), {-1, -1});
    for (std::size_t x = 0; x < map.size(); ++x) {
      const Index s = map[x];
      if (s < 0 || s >= counts[d]) return false;
      auto& slot = o[static_cast<std::size_t>(s)];
      if (slot[0] < 0)
        slot[0] = static_cast<Index>(x);
      else if (slot[1] < 0)
        slot[1] = static_cast<Index>(x);
      else
        return false;  // three cells into one: not a sewing of two sides
    }
    for (const auto& slot : o)
      if (slot[0] < 0) return false;
  }
  return true;
}

/// Edges: their vertices, renamed; the smaller first.
void rename_edges(const View& old, const Renumbering& old_to_new, const OldCells& olds, CellId count,
                  Csr& edges) {
  const auto& v_of = old_to_new[0];
  edges.offsets.resize(static_cast<std::size_t>(count) + 1);
  edges.indices.resize(2 * static_cast<std::size_t>(count));
  for (std::size_t s = 0; s < static_cast<std::size_t>(count); ++s) {
    const auto row = old.faces(1).row(static_cast<std::size_t>(olds[1][s][0]));
    const Index a = v_of[static_cast<std::size_t>(row[0])], b = v_of[static_cast<std::size_t>(row[1])];
    edges.offsets[s + 1] = static_cast<std::int64_t>(2 * (s + 1));
    edges.indices[2 * s] = std::min(a, b);
    edges.indices[2 * s + 1] = std::max(a, b);
  }
}

/// 2-cells: the loop renamed. In a 3-complex a sewn 2-cell is seen from the lower
/// of its two 3-cells, which saw its own old 2-cell that way; `seen_from` gets that
/// 3-cell (-1 for 2-cells not sewn). False where the derivation does not apply.
bool rename_loops(const View& old, const Renumbering& old_to_new, const OldCells& olds, CellId count,
                  Csr& loops, Csr& loop_vertices, std::vector<Index>& seen_from) {
  const int D = old.dimension();
  const auto& v_of = old_to_new[0];
  const auto& e_of = old_to_new[1];
  const auto n2 = static_cast<std::size_t>(count);
  seen_from.assign(n2, -1);
  loops.offsets.assign(1, 0);
  loop_vertices.offsets.assign(1, 0);
  std::vector<Index> e, v;
  for (std::size_t s = 0; s < n2; ++s) {
    Index r = olds[2][s][0];
    if (olds[2][s][1] >= 0) {
      if (D == 2) return false;  // top cells do not merge
      const Index rb = olds[2][s][1];
      const auto ca = old.cofaces(2).row(static_cast<std::size_t>(r)),
                 cb = old.cofaces(2).row(static_cast<std::size_t>(rb));
      if (ca.size() != 1 || cb.size() != 1) return false;
      const Index va = old_to_new[3][static_cast<std::size_t>(ca[0])],
                  vb = old_to_new[3][static_cast<std::size_t>(cb[0])];
      if (va == vb) return false;  // a 3-cell glued to itself: let the map say which side is first
      if (vb < va) r = rb;
      seen_from[s] = std::min(va, vb);
    }
    const auto re = old.faces(2).row(static_cast<std::size_t>(r));
    const auto rv = old.loops().row(static_cast<std::size_t>(r));
    e.resize(re.size());
    v.resize(rv.size());
    for (std::size_t k = 0; k < re.size(); ++k) {
      e[k] = e_of[static_cast<std::size_t>(re[k])];
      v[k] = v_of[static_cast<std::size_t>(rv[k])];
    }
    rotate_to_smallest(e, v);
    loops.push_row(e);
    loop_vertices.push_row(v);
  }
  return true;
}

/// 3-cells: their 2-cells renamed, by increasing id; a sewn 2-cell is +1 for the
/// 3-cell it is seen from and -1 for the other. False where 3-cells merged.
bool rename_volumes(const View& old, const Renumbering& old_to_new, const OldCells& olds, CellId count,
                    const std::vector<Index>& seen_from, Csr& vols, std::vector<std::int8_t>& sign) {
  vols.offsets.assign(1, 0);
  const auto old_sign = old.top_orientation();
  std::vector<std::pair<Index, std::int8_t>> row;
  std::vector<Index> ids;
  for (std::size_t c = 0; c < static_cast<std::size_t>(count); ++c) {
    if (olds[3][c][1] >= 0) return false;  // 3-cells do not merge
    const auto r = static_cast<std::size_t>(olds[3][c][0]);
    const auto begin = static_cast<std::size_t>(old.faces(3).offsets[r]);
    const auto faces = old.faces(3).row(r);
    row.clear();
    for (std::size_t k = 0; k < faces.size(); ++k) {
      const Index s = old_to_new[2][static_cast<std::size_t>(faces[k])];
      const Index from = seen_from[static_cast<std::size_t>(s)];
      row.emplace_back(s, from < 0 ? old_sign[begin + k]
                                   : static_cast<std::int8_t>(from == static_cast<Index>(c) ? 1 : -1));
    }
    if (!push_volume_row(row, vols, sign, ids)) return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<View> view_after_identification(const View& old, const Renumbering& old_to_new,
                                                const Counts& counts, std::uint64_t version) {
  const int D = old.dimension();
  if (D < 2) return nullptr;
  OldCells olds;
  if (!old_cells_of_new(old, old_to_new, counts, olds)) return nullptr;
  auto view = std::make_unique<View>(D, version);
  ViewAccess::set_counts(*view, counts);
  Csr& edges = ViewAccess::faces(*view, 1);
  Csr& loops = ViewAccess::faces(*view, 2);
  Csr& loop_vertices = ViewAccess::loops(*view);
  rename_edges(old, old_to_new, olds, counts[1], edges);
  std::vector<Index> seen_from;
  if (!rename_loops(old, old_to_new, olds, counts[2], loops, loop_vertices, seen_from)) return nullptr;
  auto& sign = ViewAccess::top_orientation(*view);
  if (D == 3) {
    if (!rename_volumes(old, old_to_new, olds, counts[3], seen_from, ViewAccess::faces(*view, 3), sign))
      return nullptr;
  } else {
    sign = loop_signs(edges, loops, loop_vertices);
  }
  ViewAccess::finish(*view);
  return view;
}

}  // namespace topocoll::detail
