#pragma once
// The raw CGAL baseline of the benches: the flagship sheet built directly on the same
// Linear Cell Complex type as topocoll's map.
#include <algorithm>
#include <array>
#include <cstdint>
#include <unordered_map>

#include "complex/map_backend.hpp"

namespace bench {

using RawMap = topocoll::detail::Lcc<3>;

/// Raw CGAL building the sheet the way CGAL's manual shows: make_hexahedron per cube,
/// sew<3> on shared faces (keyed by their corners' integer coordinates: the flat
/// geometry), then one id attribute per edge, face and volume (and, if asked, ids on
/// the vertex attributes). Returns the number of darts.
inline std::size_t raw_cgal_sheet(topocoll::CellId nx, topocoll::CellId ny, RawMap& map,
                                  bool number_vertices) {
  using Point = RawMap::Point;
  using Dart = RawMap::Dart_handle;
  using topocoll::CellId;
  using topocoll::Index;
  auto key_of = [&](Dart d) {
    std::array<std::int64_t, 4> k;
    int i = 0;
    for (auto it = map.darts_of_orbit<1>(d).begin(); it != map.darts_of_orbit<1>(d).end(); ++it) {
      const Point& p = map.point(it);
      k[static_cast<std::size_t>(i++)] =
          (static_cast<std::int64_t>(p.x()) * (ny + 1) + static_cast<std::int64_t>(p.y())) * 2 +
          static_cast<std::int64_t>(p.z());
    }
    std::sort(k.begin(), k.end());
    return (((k[0] * 2654435761LL) ^ k[1]) * 40503LL ^ k[2]) * 97LL ^ k[3];
  };
  std::unordered_map<std::int64_t, Dart> open_faces;
  open_faces.reserve(static_cast<std::size_t>(3 * nx * ny));
  for (CellId i = 0; i < nx; ++i)
    for (CellId j = 0; j < ny; ++j) {
      const double x = double(i), y = double(j);
      Dart d =
          map.make_hexahedron(Point(x, y, 0), Point(x + 1, y, 0), Point(x + 1, y + 1, 0), Point(x, y + 1, 0),
                              Point(x, y + 1, 1), Point(x, y, 1), Point(x + 1, y, 1), Point(x + 1, y + 1, 1));
      for (auto f = map.one_dart_per_incident_cell<2, 3>(d).begin();
           f != map.one_dart_per_incident_cell<2, 3>(d).end(); ++f) {
        Dart face = f;
        const std::int64_t key = key_of(face);
        auto it = open_faces.find(key);
        if (it == open_faces.end()) {
          open_faces.emplace(key, face);
          continue;
        }
        Dart d2 = it->second;
        while (map.point(map.beta<1>(d2)) != map.point(face)) d2 = map.beta<1>(d2);
        map.sew<3>(face, d2);
        open_faces.erase(it);
      }
    }
  Index next = 0;
  for (auto it = map.one_dart_per_cell<1>().begin(); it != map.one_dart_per_cell<1>().end(); ++it) {
    auto a = map.create_attribute<1>();
    a->info() = next++;
    map.set_attribute<1>(it, a);
  }
  next = 0;
  for (auto it = map.one_dart_per_cell<2>().begin(); it != map.one_dart_per_cell<2>().end(); ++it) {
    auto a = map.create_attribute<2>();
    a->info() = next++;
    map.set_attribute<2>(it, a);
  }
  next = 0;
  for (auto it = map.one_dart_per_cell<3>().begin(); it != map.one_dart_per_cell<3>().end(); ++it) {
    auto a = map.create_attribute<3>();
    a->info() = next++;
    map.set_attribute<3>(it, a);
  }
  if (number_vertices) {
    next = 0;
    for (auto it = map.attributes<0>().begin(); it != map.attributes<0>().end(); ++it) it->info() = next++;
  }
  return map.number_of_darts();
}

}  // namespace bench
