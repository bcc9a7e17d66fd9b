#pragma once
// MapBackend: the cells' ids and attributes as a whole: counts, renumbering after
// an edit, the validity check, memory and points. Included only by map_backend_2/3.cpp.
#include <string>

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
void MapBackend<D>::count_ids(CellId rows, std::vector<std::uint32_t>& use) const {
  use.assign(static_cast<std::size_t>(rows), 0);
  auto& cells = m().template attributes<i>();
  for (auto it = cells.begin(); it != cells.end(); ++it) {
    const Index id = it->info();
    if (id >= 0 && static_cast<CellId>(id) < rows) ++use[static_cast<std::size_t>(id)];
  }
}

template <int D>
std::array<std::vector<std::uint32_t>, 4> MapBackend<D>::id_use(const Counts& rows) const {
  std::array<std::vector<std::uint32_t>, 4> use;
  count_ids<0>(rows[0], use[0]);
  count_ids<1>(rows[1], use[1]);
  count_ids<2>(rows[2], use[2]);
  if constexpr (D == 3) count_ids<3>(rows[3], use[3]);
  return use;
}

template <int D>
template <int i>
void MapBackend<D>::renumber_ids(const std::vector<Index>& old_to_new) {
  auto& cells = map_.template attributes<i>();
  for (auto it = cells.begin(); it != cells.end(); ++it)
    it->info() = old_to_new[static_cast<std::size_t>(it->info())];
}

template <int D>
void MapBackend<D>::renumber(const Renumbering& old_to_new) {
  renumber_ids<0>(old_to_new[0]);
  renumber_ids<1>(old_to_new[1]);
  renumber_ids<2>(old_to_new[2]);
  if constexpr (D == 3) renumber_ids<3>(old_to_new[3]);
  dart_cache_valid_ = false;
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
  return problem;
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
void MapBackend<D>::set_points(std::span<const double> xyz) {
  auto& vs = map_.template attributes<0>();
  for (auto it = vs.begin(); it != vs.end(); ++it) {
    const auto v = static_cast<std::size_t>(it->info());
    it->point() = Point(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
  }
}

}  // namespace topocoll::detail
