#pragma once
// MapBackend: the local operations of Complex::edit (split, insert, remove,
// contract) on darts kept in slots, with the record of the darts they touch that
// view_after_ops reads. Included only by map_backend_2/3.cpp.
#include "complex/map_backend.hpp"

namespace topocoll::detail {

template <int D>
void MapBackend<D>::begin_ops(EditSink& sink) {
  sink_ = &sink;
  counts_before_ops_ = {};
  for_each_dim([&](auto i) { counts_before_ops_[i] = static_cast<CellId>(cells<i>().size()); });
  slots_.clear();
  slot_of_dart_.clear();
  touched_.clear();
  touched_mark_ = map_.get_new_mark();
  undo_.begin(map_, counts_before_ops_);
  install_merge_hooks(sink);
  install_split_hooks(sink);
}

template <int D>
void MapBackend<D>::end_ops() {
  undo_.release_marks(map_);
  release_ops();
}

template <int D>
void MapBackend<D>::release_ops() {
  // Removed darts took their marks with them; the others give theirs back.
  for (Dart x : touched_)
    if (map_.is_dart_used(x) && map_.is_marked(x, touched_mark_)) map_.unmark(x, touched_mark_);
  map_.free_mark(touched_mark_);
  remove_merge_hooks();
  remove_split_hooks();
  sink_ = nullptr;
  slots_.clear();
  slot_of_dart_.clear();
}

template <int D>
void MapBackend<D>::abort_ops() {
  const Counts rows = counts_before_ops_;
  remove_merge_hooks();
  remove_split_hooks();
  undo_.rollback(map_, [this](auto dim, auto handle) {
    cells<decltype(dim)::value>()[static_cast<std::size_t>(handle->info())] = handle;
  });
  release_ops();
  touched_.clear();
  // The ids the operations handed out are free again.
  for_each_dim([&](auto i) { cells<i>().resize(static_cast<std::size_t>(rows[i])); });
}

/// Records the darts of cell `x` of dimension i, and the darts across them, whose
/// cells' rows an operation on it may change (its faces, its cofaces, the cells on
/// its other side); with their neighbours around their 2-cells, which outlive a
/// contraction or removal of x.
template <int D>
template <int i>
void MapBackend<D>::touch(Dart x) {
  // Each dart once (a mark on the calling thread): operations in a row touch the
  // same cells, and the list would otherwise hold every dart many times.
  auto record = [&](Dart y) {
    if (map_.is_marked(y, touched_mark_)) return;
    map_.mark(y, touched_mark_);
    touched_.push_back(y);
  };
  auto near = [&](Dart y) {
    record(y);
    record(map_.template beta<0>(y));
    record(map_.template beta<1>(y));
  };
  for (auto it = map_.template darts_of_cell<i>(x).begin(); it != map_.template darts_of_cell<i>(x).end();
       ++it) {
    const Dart y = it;
    near(y);
    if (!map_.template is_free<D>(y)) near(map_.template beta<D>(y));
  }
}

template <int D>
auto MapBackend<D>::cell_slot(int d, Index id) -> Slot {
  TC_REQUIRE(d >= 0 && d <= D, ValueError, "Complex::edit: no " << d << "-cells in a " << D << "-complex");
  const auto before = static_cast<std::size_t>(counts_before_ops_[static_cast<std::size_t>(d)]);
  TC_REQUIRE(id >= 0 && static_cast<std::size_t>(id) < before, IndexError,
             "Complex::edit: " << d << "-cell " << id << " does not exist (0.." << before << ")");
  // A cell a removal or a merge took earlier in the edit is gone.
  TC_REQUIRE(id_alive(d, id), TopologyError,
             "Complex::edit: " << d << "-cell " << id << " was removed (or merged) earlier in this edit");
  return keep(dart_of_cell(d, id));
}

template <int D>
bool MapBackend<D>::slot_alive(Slot s) const {
  return s >= 0 && static_cast<std::size_t>(s) < slots_.size() &&
         slots_[static_cast<std::size_t>(s)] != Map::null_handle;
}

/// The slot of a dart: one per dart, however often it is asked for.
template <int D>
auto MapBackend<D>::keep(Dart d) -> Slot {
  const auto [it, made] = slot_of_dart_.try_emplace(&*d, static_cast<Slot>(slots_.size()));
  if (made) slots_.push_back(d);
  return it->second;
}

template <int D>
auto MapBackend<D>::split_edge(Slot edge) -> std::pair<Slot, Slot> {
  const Dart d = dart(edge);
  const Index old = edge_id(d);
  undo_.template save_star<1>(map_, d);
  auto vertex = map_.create_vertex_attribute(map_.point(d));
  vertex->info() = sink_->create(0);
  register_cell<0>(vertex);
  touch<1>(d);
  const Dart v = map_.insert_cell_0_in_cell_1(d, vertex);
  undo_.created(map_, darts_of<0>(v));
  touch<0>(v);
  // v starts the half after the new vertex, d stays on the first: the new edge
  // is v's half whichever of them the split hook gave the new id.
  const Dart half = v;
  TC_REQUIRE(edge_id(half) != edge_id(d) && (edge_id(half) == old || edge_id(d) == old), std::logic_error,
             "internal error: split_edge made no new edge");
  return {keep(v), keep(half)};
}

template <int D>
auto MapBackend<D>::split_face(Slot face, Slot a, Slot b) -> std::pair<Slot, Slot> {
  const Dart f = dart(face);
  const auto va = map_.template attribute<0>(dart(a)), vb = map_.template attribute<0>(dart(b));
  Dart da = Map::null_handle, db = Map::null_handle;
  std::size_t ia = 0, ib = 0, size = 0;
  for (Dart x = f;;) {
    if (map_.template attribute<0>(x) == va) {
      da = x;
      ia = size;
    }
    if (map_.template attribute<0>(x) == vb) {
      db = x;
      ib = size;
    }
    ++size;
    x = map_.template beta<1>(x);
    if (x == f) break;
  }
  const Index fid = face_id(f);
  TC_REQUIRE(da != Map::null_handle && db != Map::null_handle, TopologyError,
             "Complex::edit: split_face: vertices " << va->info() << " and " << vb->info()
                                                    << " are not both on 2-cell " << fid);
  const std::size_t gap = ia > ib ? ia - ib : ib - ia;
  TC_REQUIRE(da != db && gap != 1 && gap + 1 != size, TopologyError,
             "Complex::edit: split_face: vertices "
                 << va->info() << " and " << vb->info() << " of 2-cell " << fid
                 << " are the same or adjacent; the new edge would bound a 2-gon");
  TC_REQUIRE(map_.is_insertable_cell_1_in_cell_2(da, db), TopologyError,
             "Complex::edit: split_face: CGAL cannot insert an edge between vertices "
                 << va->info() << " and " << vb->info() << " of 2-cell " << fid);
  undo_.template save_star<2>(map_, da);
  touch<2>(da);
  const Dart e = map_.insert_cell_1_in_cell_2(da, db);
  undo_.created(map_, darts_of<1>(e));
  name_new_cells(e);
  touch<1>(e);
  // The part the handle's dart f is not in, whichever of them kept the old id.
  const Dart part = face_id(e) != face_id(f) ? e : map_.template beta<2>(e);
  return {keep(e), keep(part)};
}

template <int D>
auto MapBackend<D>::split_volume(Slot volume, std::span<const Slot> loop) -> std::pair<Slot, Slot> {
  if constexpr (D != 3) {
    TC_FAIL(TopologyError, "Complex::edit: split_volume needs a 3-complex");
  } else {
    const Dart c = dart(volume);
    const Index cid = volume_id(c);
    TC_REQUIRE(loop.size() >= 3, TopologyError,
               "Complex::edit: split_volume: a loop of " << loop.size() << " vertices (at least 3)");
    const std::vector<Dart> in_volume = darts_of<3>(c);
    std::vector<Dart> path;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const auto from = map_.template attribute<0>(dart(loop[k]));
      const auto to = map_.template attribute<0>(dart(loop[(k + 1) % loop.size()]));
      Dart step = Map::null_handle;
      for (Dart x : in_volume)
        if (map_.template attribute<0>(x) == from &&
            map_.template attribute<0>(map_.template beta<1>(x)) == to)
          step = x;
      TC_REQUIRE(step != Map::null_handle, TopologyError,
                 "Complex::edit: split_volume: no edge of 3-cell "
                     << cid << " runs from vertex " << from->info() << " to vertex " << to->info()
                     << " (the loop must follow edges of the 3-cell)");
      path.push_back(step);
    }
    TC_REQUIRE(map_.is_insertable_cell_2_in_cell_3(path.begin(), path.end()), TopologyError,
               "Complex::edit: split_volume: CGAL cannot insert a 2-cell along this loop in 3-cell " << cid);
    undo_.template save_star<3>(map_, c);
    touch<3>(c);
    const Dart f = map_.insert_cell_2_in_cell_3(path.begin(), path.end());
    undo_.created(map_, darts_of<2>(f));
    name_new_cells(f);
    touch<2>(f);
    const Dart part = volume_id(f) != volume_id(c) ? f : map_.template beta<3>(f);
    return {keep(f), keep(part)};
  }
}

template <int D>
bool MapBackend<D>::removable(int d, Dart x) {
  switch (d) {
    case 0:
      return map_.template is_removable<0>(x);
    case 1:
      return map_.template is_removable<1>(x);
    case 2:
      return map_.template is_removable<2>(x);
    case 3:
      return D == 3;
    default:
      return false;
  }
}

/// Removes the i-cell of x, after recording what it touches and the darts that go with it.
template <int D>
template <int i>
void MapBackend<D>::remove_cell_at(Dart x) {
  undo_.template save_star<i>(map_, x);
  touch<i>(x);
  const std::vector<Dart> going = darts_of<i>(x);
  map_.template remove_cell<i>(x);
  kill_slots_of(going);
}

template <int D>
void MapBackend<D>::remove(int d, Slot cell) {
  const Dart x = dart(cell);
  TC_REQUIRE(removable(d, x), TopologyError,
             "Complex::edit: remove: " << d << "-cell " << cell_id(d, x)
                                       << " cannot be removed (more than two " << d + 1
                                       << "-cells meet on it)");
  // A (D-1)-cell with a single D-cell has nothing to merge: removing it would leave
  // that D-cell open.
  TC_REQUIRE(d != D - 1 || !map_.template is_free<D>(x), TopologyError,
             "Complex::edit: remove: " << d << "-cell " << cell_id(d, x) << " is on the boundary (one " << D
                                       << "-cell); removing it would open that " << D << "-cell");
  switch (d) {
    case 0:
      remove_cell_at<0>(x);
      break;
    case 1:
      remove_cell_at<1>(x);
      break;
    case 2:
      remove_cell_at<2>(x);
      break;
    default:
      if constexpr (D == 3) remove_cell_at<3>(x);
      break;
  }
}

template <int D>
void MapBackend<D>::contract_edge(Slot edge) {
  const Dart x = dart(edge);
  const Index id = edge_id(x);
  TC_REQUIRE(map_.template is_contractible<1>(x), TopologyError,
             "Complex::edit: contract: edge " << id << " cannot be contracted");
  undo_.template save_star<1>(map_, x);
  touch<1>(x);
  const std::vector<Dart> going = darts_of<1>(x);
  map_.template contract_cell<1>(x);
  kill_slots_of(going);
}

template <int D>
std::vector<CellId> MapBackend<D>::face_vertex_ids(Slot face) const {
  std::vector<CellId> out;
  for (Dart x : loop(dart(face))) out.push_back(vertex_id(x));
  return out;
}

template <int D>
auto MapBackend<D>::face_vertices(Slot face) -> std::vector<Slot> {
  std::vector<Slot> out;
  for (Dart x : loop(dart(face))) out.push_back(keep(x));
  return out;
}

/// Cells that an insertion made without an attribute (the new edge of a split
/// 2-cell, the new 2-cell of a split 3-cell) get one, with a new id.
template <int D>
void MapBackend<D>::name_new_cells(Dart d) {
  if (map_.template attribute<1>(d) == Map::null_handle) {
    auto e = map_.template create_attribute<1>();
    e->info() = sink_->create(1);
    register_cell<1>(e);
    map_.template set_attribute<1>(d, e);
  }
  if (map_.template attribute<2>(d) == Map::null_handle) {
    auto f = map_.template create_attribute<2>();
    f->info() = sink_->create(2);
    register_cell<2>(f);
    map_.template set_attribute<2>(d, f);
  }
}

/// `going` are the darts of the cell an operation removed (looked up before it):
/// the slots on them cannot be used (found through the index, not a scan of every
/// slot: a removal costs its own darts, not the edit's slots).
template <int D>
void MapBackend<D>::kill_slots_of(const std::vector<Dart>& going) {
  for (Dart g : going) {
    if (map_.is_dart_used(g)) continue;
    if (const auto it = slot_of_dart_.find(&*g); it != slot_of_dart_.end()) {
      slots_[static_cast<std::size_t>(it->second)] = Map::null_handle;
      slot_of_dart_.erase(it);
    }
  }
}

template <int D>
void MapBackend<D>::install_split_hooks(EditSink& sink) {
  // The part split off gets the next id and joins the id table.
  auto hook = [this, &sink](auto dim) {
    constexpr int i = decltype(dim)::value;
    map_.template onsplit_functor<i>() = [this, &sink](auto& a, auto& b) {
      b.info() = sink.split(i, a.info());
      register_cell<i>(map_.template attributes<i>().iterator_to(b));
    };
  };
  for_each_dim(hook);
}

template <int D>
void MapBackend<D>::remove_split_hooks() {
  map_.template onsplit_functor<0>().clear();
  map_.template onsplit_functor<1>().clear();
  map_.template onsplit_functor<2>().clear();
  if constexpr (D == 3) map_.template onsplit_functor<3>().clear();
}

}  // namespace topocoll::detail
