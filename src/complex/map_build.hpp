#pragma once
// MapBackend: building the map from incidence (darts streamed per top cell from a
// DartPlan, never held in a per-dart table). Included only by map_backend_2/3.cpp.
#include "complex/dart_plan.hpp"
#include "complex/map_backend.hpp"
#include "core/check.hpp"

namespace topocoll::detail {

template <int D>
template <int i>
auto MapBackend<D>::create_cells(CellId count) -> std::vector<Handle<i>> {
  std::vector<Handle<i>> cells(static_cast<std::size_t>(count));
  map_.template attributes<i>().reserve(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) {
    cells[c] = map_.template create_attribute<i>();
    cells[c]->info() = static_cast<Index>(c);
  }
  return cells;
}

template <int D>
auto MapBackend<D>::create_vertices(CellId count, std::span<const double> xyz) -> std::vector<Handle<0>> {
  std::vector<Handle<0>> vertices(static_cast<std::size_t>(count));
  map_.template attributes<0>().reserve(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    vertices[v] = map_.create_vertex_attribute(Point(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]));
    vertices[v]->info() = static_cast<Index>(v);
  }
  return vertices;
}

/// The attributes of every cell, by id.
template <int D>
struct MapBackend<D>::CellHandles {
  std::vector<Handle<0>> vertices;
  std::vector<Handle<1>> edges;
  std::vector<Handle<2>> faces;
  std::vector<Handle<D>> volumes;  // D = 3 only
};

/// Where the second use of a 2-cell (D = 3) or an edge (D = 2) finds its partner.
template <int D>
struct MapBackend<D>::FirstSides {
  std::vector<Dart> first_use;
  std::vector<std::uint8_t> first_flipped;  // D = 3: whether the first side turns against the stored loop
};

/// The darts of one top cell with their attributes, linked around their 2-cells (beta1).
template <int D>
void MapBackend<D>::create_darts(const TopCellDarts& t, const CellHandles& cells, std::vector<Dart>& local) {
  const std::size_t n = t.vertex.size();
  local.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Dart d = map_.create_dart();
    local[i] = d;
    map_.template set_dart_attribute<0>(d, cells.vertices[static_cast<std::size_t>(t.vertex[i])]);
    map_.template set_dart_attribute<1>(d, cells.edges[static_cast<std::size_t>(t.edge[i])]);
    map_.template set_dart_attribute<2>(d, cells.faces[static_cast<std::size_t>(t.face[i])]);
    if constexpr (D == 3)
      map_.template set_dart_attribute<3>(d, cells.volumes[static_cast<std::size_t>(t.top)]);
  }
  for (std::size_t i = 0; i < n; ++i)
    map_.basic_link_beta_1(local[i], local[static_cast<std::size_t>(t.beta1[i])]);
}

/// D = 3: beta2 inside the 3-cell, beta3 onto the 2-cells' first sides. The first
/// side of each 2-cell is remembered by its dart at stored position 0; the second
/// side is sewn onto it position by position.
template <int D>
void MapBackend<D>::link_3_cell(const TopCellDarts& t, const std::vector<Dart>& local, FirstSides& first) {
  for (std::size_t i = 0; i < t.vertex.size(); ++i)
    if (static_cast<std::size_t>(t.beta2[i]) > i)
      map_.template basic_link_beta_for_involution<2>(local[i], local[static_cast<std::size_t>(t.beta2[i])]);
  for (std::size_t s = 0; s + 1 < t.sides.size(); ++s) {
    const auto begin = static_cast<std::size_t>(t.sides[s]), end = static_cast<std::size_t>(t.sides[s + 1]);
    const auto f = static_cast<std::size_t>(t.face[begin]);
    if (first.first_use[f] == Map::null_handle) {
      for (std::size_t i = begin; i < end; ++i)
        if (t.stored_position[i] == 0) first.first_use[f] = local[i];
      first.first_flipped[f] = t.flipped[begin];
      continue;
    }
    for (std::size_t i = begin; i < end; ++i) {
      Dart partner = first.first_use[f];
      for (Index step = 0; step < t.stored_position[i]; ++step)
        partner = first.first_flipped[f] ? map_.template beta<0>(partner) : map_.template beta<1>(partner);
      map_.template basic_link_beta_for_involution<3>(local[i], partner);
    }
  }
}

/// D = 2: beta2 across each edge, onto the edge's first use.
template <int D>
void MapBackend<D>::link_2_cell(const TopCellDarts& t, const std::vector<Dart>& local, FirstSides& first) {
  for (std::size_t i = 0; i < t.vertex.size(); ++i) {
    Dart& use = first.first_use[static_cast<std::size_t>(t.edge[i])];
    if (use == Map::null_handle)
      use = local[i];
    else
      map_.template basic_link_beta_for_involution<2>(use, local[i]);
  }
}

/// The incidence can let cells meet at a vertex or an edge without being glued around
/// it (two fans of 2-cells sharing only a vertex, two 3-cells sharing only an edge), or
/// list as one 3-cell two shells that do not touch: the map then has two orbits
/// carrying one attribute, which CGAL's is_valid() refuses and the edits would corrupt.
/// The DartPlan sees cells, not orbits; this counts the orbits once the darts exist.
template <int D>
template <int i>
void MapBackend<D>::check_one_orbit_per_cell() {
  std::vector<std::uint8_t> seen(map_.template attributes<i>().size(), 0);
  auto cells = map_.template one_dart_per_cell<i>();
  for (auto it = cells.begin(); it != cells.end(); ++it) {
    const auto id = static_cast<std::size_t>(map_.template attribute<i>(it)->info());
    if (seen[id]++ == 0) continue;
    if constexpr (i == D)
      TC_FAIL(TopologyError, "from_incidence: " << D << "-cell " << id
                                                << " is not one piece: its faces form separate shells");
    else
      TC_FAIL(TopologyError, "from_incidence: " << (i == 0   ? "vertex "
                                                    : i == 1 ? "edge "
                                                             : "2-cell ")
                                                << id
                                                << " is pinched: the cells around it form separate fans that "
                                                   "meet only there; a combinatorial map holds only manifold "
                                                   "complexes");
  }
}

template <int D>
void MapBackend<D>::build(const IncidenceData& in, std::span<const double> xyz) {
  const DartPlan plan(in);
  map_.darts().reserve(static_cast<std::size_t>(plan.total_darts()));
  CellHandles cells;
  cells.vertices = create_vertices(in.vertices, xyz);
  cells.edges = create_cells<1>(in.count(1));
  cells.faces = create_cells<2>(in.count(2));
  if constexpr (D == 3) cells.volumes = create_cells<D>(in.count(3));
  FirstSides first;
  first.first_use.assign(static_cast<std::size_t>(in.count(D - 1)), Map::null_handle);
  first.first_flipped.assign(D == 3 ? first.first_use.size() : 0, 0);
  std::vector<Dart> local;
  plan.for_each_top_cell([&](const TopCellDarts& t) {
    create_darts(t, cells, local);
    if constexpr (D == 3)
      link_3_cell(t, local, first);
    else
      link_2_cell(t, local, first);
  });
  check_one_orbit_per_cell<0>();
  check_one_orbit_per_cell<1>();
  if constexpr (D == 3) check_one_orbit_per_cell<3>();
  // The handles by id are the id table the edits keep up to date.
  this->template cells<0>() = std::move(cells.vertices);
  this->template cells<1>() = std::move(cells.edges);
  this->template cells<2>() = std::move(cells.faces);
  if constexpr (D == 3) this->template cells<3>() = std::move(cells.volumes);
}

}  // namespace topocoll::detail
