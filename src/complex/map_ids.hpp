#pragma once
// MapBackend: the cells' ids and attributes as a whole: counts, renumbering after
// an edit, the validity check, memory and points. Included only by map_backend_2/3.cpp.
#include <string>
#include <unordered_map>

#include "complex/map_backend.hpp"

namespace topocoll::detail {

template <int D>
Counts MapBackend<D>::counts() const {
  Counts c{};
  c[0] = static_cast<CellId>(map_.template number_of_attributes<0>());
  c[1] = static_cast<CellId>(map_.template number_of_attributes<1>());
  c[2] = static_cast<CellId>(map_.template number_of_attributes<2>());
  if constexpr (D == 3) c[3] = static_cast<CellId>(map_.template number_of_attributes<3>());
  return c;
}

template <int D>
template <int i>
void MapBackend<D>::index_cells_of() {
  auto& table = cells<i>();
  table.assign(static_cast<std::size_t>(map_.template number_of_attributes<i>()), Handle<i>());
  auto& all = map_.template attributes<i>();
  for (auto it = all.begin(); it != all.end(); ++it) {
    const Index id = it->info();
    TC_REQUIRE(id >= 0 && static_cast<std::size_t>(id) < table.size(), std::logic_error,
               "internal error: " << i << "-cell id " << id << " is out of range");
    table[static_cast<std::size_t>(id)] = it;
  }
}

template <int D>
void MapBackend<D>::index_cells() {
  for_each_dim([&](auto i) { index_cells_of<i>(); });
}

template <int D>
void MapBackend<D>::keep_cell_darts(const MapBackend& other) {
  // CGAL's copy makes the darts in the order of the original's, into an empty
  // container: the k-th dart of the copy is the copy of the k-th of the original.
  TC_REQUIRE(map_.number_of_darts() == other.map_.number_of_darts(), std::logic_error,
             "internal error: a copied map has " << map_.number_of_darts() << " darts, not "
                                                 << other.map_.number_of_darts());
  std::unordered_map<const void*, Dart> copy_of;
  copy_of.reserve(map_.number_of_darts());
  auto mine = m().darts().begin();
  for (auto theirs = other.m().darts().begin(); theirs != other.m().darts().end(); ++theirs, ++mine)
    copy_of.emplace(&*theirs, mine);
  for_each_dim([&](auto i) {
    auto& table = cells<i>();
    const auto& original = other.template cells<i>();
    for (std::size_t id = 0; id < table.size(); ++id) table[id]->set_dart(copy_of.at(&*original[id]->dart()));
  });
}

template <int D>
bool MapBackend<D>::id_alive(int d, Index id) const {
  return d >= 0 && d <= D && on_dim(d, [&](auto i) { return cell_alive<i>(id); });
}

template <int D>
std::array<std::vector<Index>, 4> MapBackend<D>::touched_ids() const {
  std::array<std::vector<Index>, 4> out;
  for_each_dim([&](auto i) { out[i] = undo_.template saved_ids<i>(); });
  return out;
}

template <int D>
template <int i>
void MapBackend<D>::move_ids_of(std::span<const std::pair<Index, Index>> moves, CellId count) {
  auto& table = cells<i>();
  for (const auto& [from, to] : moves) {
    const Handle<i> h = table[static_cast<std::size_t>(from)];
    h->info() = to;
    table[static_cast<std::size_t>(to)] = h;
    if constexpr (i == D && D == 3) {
      // A 3-cell's new id can change which side of its 2-cells is canonical (seen
      // from the lower-id 3-cell): its rows and its neighbours' are read again.
      for (auto it = map_.template darts_of_cell<3>(h->dart()).begin();
           it != map_.template darts_of_cell<3>(h->dart()).end(); ++it) {
        touched_.push_back(it);
        if (!map_.template is_free<3>(it)) touched_.push_back(map_.template beta<3>(it));
      }
    }
  }
  table.resize(static_cast<std::size_t>(count));
}

template <int D>
void MapBackend<D>::move_ids(int d, std::span<const std::pair<Index, Index>> moves, CellId count) {
  on_dim(d, [&](auto i) { move_ids_of<i>(moves, count); });
}

template <int D>
template <int i>
void MapBackend<D>::check_ids(CellId count, std::string& problem) const {
  if (!problem.empty()) return;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(count), 0);
  auto& cells = m().template attributes<i>();
  for (auto it = cells.begin(); it != cells.end(); ++it) {
    const Index id = it->info();
    if (id < 0 || static_cast<CellId>(id) >= count || seen[static_cast<std::size_t>(id)]++) {
      problem = "the ids of the " + std::to_string(i) + "-cells are not dense and unique (id " +
                std::to_string(id) + ")";
      return;
    }
    if (it->dart() == Map::null_handle || m().template attribute<i>(it->dart()) != it) {
      problem = "the " + std::to_string(i) + "-cell " + std::to_string(id) + " has an inconsistent dart";
      return;
    }
  }
}

template <int D>
std::string MapBackend<D>::validate() const {
  // The combinatorial map's own check, without the messages LCC's prints to stderr
  // (the per-dart vertex check follows below).
  if (!static_cast<const typename Map::Base::Base&>(map_).is_valid(false))
    return "CGAL's is_valid() fails on the combinatorial map";
  for (auto it = m().darts().begin(); it != m().darts().end(); ++it) {
    const Dart d = it;
    if (m().template attribute<0>(d) == Map::null_handle ||
        m().template attribute<1>(d) == Map::null_handle || m().template attribute<2>(d) == Map::null_handle)
      return "a dart has no vertex, edge or 2-cell attribute";
    if constexpr (D == 3)
      if (m().template attribute<3>(d) == Map::null_handle) return "a dart has no 3-cell attribute";
    if (m().template is_free<1>(d)) return "a dart has no successor around its 2-cell (an open 2-cell)";
  }
  const Counts n = counts();
  std::string problem;
  check_ids<0>(n[0], problem);
  check_ids<1>(n[1], problem);
  check_ids<2>(n[2], problem);
  if constexpr (D == 3) check_ids<3>(n[3], problem);
  if (!problem.empty()) return problem;
  // Each attribute's count of the darts that carry it: CGAL erases an attribute when
  // it drops to zero, so a wrong count would free a live cell later.
  check_references<0>(problem);
  check_references<1>(problem);
  check_references<2>(problem);
  if constexpr (D == 3) check_references<3>(problem);
  return problem;
}

template <int D>
template <int i>
void MapBackend<D>::check_references(std::string& problem) const {
  if (!problem.empty()) return;
  const auto& table = cells<i>();
  std::vector<std::size_t> uses(table.size(), 0);
  for (auto it = m().darts().begin(); it != m().darts().end(); ++it)
    ++uses[static_cast<std::size_t>(m().template attribute<i>(it)->info())];
  for (std::size_t id = 0; id < table.size(); ++id) {
    if (table[id] == Map::null_handle || !m().template is_attribute_used<i>(table[id]) ||
        table[id]->info() != static_cast<Index>(id)) {
      problem = "the id table of the " + std::to_string(i) + "-cells is stale at id " + std::to_string(id);
      return;
    }
    const Dart x = table[id]->dart();
    if (!m().is_dart_used(x) || m().template attribute<i>(x) != table[id]) {
      problem =
          "the " + std::to_string(i) + "-cell " + std::to_string(id) + " names a dart that is not its own";
      return;
    }
    if (m().template get_attribute_ref_counting<i>(table[id]) != uses[id]) {
      problem = "the " + std::to_string(i) + "-cell " + std::to_string(id) + " is carried by " +
                std::to_string(uses[id]) + " darts but counts " +
                std::to_string(m().template get_attribute_ref_counting<i>(table[id]));
      return;
    }
  }
}

template <int D>
std::vector<std::array<Index, 5>> MapBackend<D>::cell_darts() const {
  std::vector<std::array<Index, 5>> out;
  const Counts n = counts();
  for (int d = 0; d <= D; ++d)
    for (Index id = 0; id < n[static_cast<std::size_t>(d)]; ++id) {
      const Dart x = dart_of_cell(d, id);
      out.push_back({vertex_id(x), edge_id(x), face_id(x), volume_id(x), vertex_id(m().template beta<1>(x))});
    }
  return out;
}

template <int D>
std::size_t MapBackend<D>::memory_bytes() const {
  std::size_t total = map_.darts().capacity() * sizeof(typename Map::Dart);
  total += map_.template attributes<0>().capacity() * sizeof(typename Map::template Attribute_type<0>::type);
  total += map_.template attributes<1>().capacity() * sizeof(typename Map::template Attribute_type<1>::type);
  total += map_.template attributes<2>().capacity() * sizeof(typename Map::template Attribute_type<2>::type);
  if constexpr (D == 3)
    total +=
        map_.template attributes<3>().capacity() * sizeof(typename Map::template Attribute_type<3>::type);
  return total;
}

template <int D>
void MapBackend<D>::set_points_of(std::span<const Index> vertices, std::span<const double> xyz) {
  for (std::size_t i = 0; i < vertices.size(); ++i)
    cells<0>()[static_cast<std::size_t>(vertices[i])]->point() =
        Point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
}

}  // namespace topocoll::detail
