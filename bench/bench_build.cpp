// Building the flagship sheet: topocoll's builder beside raw CGAL building the same
// map (the same Linear Cell Complex type, with an id attribute on every cell) in
// the way CGAL's manual shows: make_hexahedron per cube, sew<3> on shared faces,
// then one attribute per edge, face and volume.
//
//   bench_build [--repeats N] [--sizes 20x2,200x200,1000x1000]
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <unordered_map>

#include "complex/map_backend.hpp"
#include "measure.hpp"
#include "topocoll/complex/builders.hpp"

using namespace topocoll;
using Map = detail::Lcc<3>;
using Dart = Map::Dart_handle;

namespace {

/// The raw CGAL way. Returns the number of darts (to keep the work observable).
std::size_t raw_cgal_sheet(CellId nx, CellId ny, Map& map) {
  using Point = Map::Point;
  // A face is identified by the integer coordinates of its corners.
  auto key_of = [&](Dart d) {
    std::array<std::int64_t, 4> k;
    int i = 0;
    for (auto it = map.darts_of_orbit<1>(d).begin(); it != map.darts_of_orbit<1>(d).end(); ++it) {
      const Point& p = map.point(it);
      k[static_cast<std::size_t>(i++)] = (static_cast<std::int64_t>(p.x()) * (ny + 1) + static_cast<std::int64_t>(p.y())) * 2 +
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
      Dart d = map.make_hexahedron(Point(x, y, 0), Point(x + 1, y, 0), Point(x + 1, y + 1, 0), Point(x, y + 1, 0),
                                   Point(x, y + 1, 1), Point(x, y, 1), Point(x + 1, y, 1), Point(x + 1, y + 1, 1));
      for (auto f = map.one_dart_per_incident_cell<2, 3>(d).begin(); f != map.one_dart_per_incident_cell<2, 3>(d).end(); ++f) {
        Dart face = f;
        const std::int64_t key = key_of(face);
        auto it = open_faces.find(key);
        if (it == open_faces.end()) {
          open_faces.emplace(key, face);
          continue;
        }
        // sew<3>(d1, d2) needs the origin of d1 where d2 ends.
        Dart other = it->second;
        Dart d2 = other;
        while (map.point(map.beta<1>(d2)) != map.point(face)) d2 = map.beta<1>(d2);
        map.sew<3>(face, d2);
        open_faces.erase(it);
      }
    }
  // The same attributes as topocoll's map: an id on every edge, face and volume.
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
  next = 0;
  for (auto it = map.attributes<0>().begin(); it != map.attributes<0>().end(); ++it) it->info() = next++;
  return map.number_of_darts();
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3;
  std::vector<std::pair<CellId, CellId>> sizes{{20, 2}, {200, 200}, {1000, 1000}};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) {
      sizes.clear();
      std::string s = argv[++i];
      for (std::size_t at = 0; at < s.size();) {
        std::size_t comma = s.find(',', at);
        if (comma == std::string::npos) comma = s.size();
        const std::string item = s.substr(at, comma - at);
        const auto x = item.find('x');
        sizes.emplace_back(std::stoll(item.substr(0, x)), std::stoll(item.substr(x + 1)));
        at = comma + 1;
      }
    }
  }
  std::printf("Building the sheet of nx x ny cubes: topocoll::sheet vs raw CGAL (make_hexahedron + sew<3>),\n");
  std::printf("same LCC type with an id attribute per cell. Medians of %d runs, each in its own process.\n\n", repeats);
  std::printf("%-10s %9s | %10s %9s %9s | %10s %9s %9s | %6s %6s | %s\n", "sheet", "cubes", "topocoll s", "us/cube",
              "B/cube", "CGAL s", "us/cube", "B/cube", "t/CGAL", "m/CGAL", "goal (1000x1000)");
  for (auto [nx, ny] : sizes) {
    const double cubes = double(nx) * double(ny);
    const int reps = cubes > 1e5 ? std::max(1, repeats) : std::max(5, repeats);
    const bench::Sample ours = bench::median_of(reps, [&] {
      return bench::seconds_of([&] {
        Complex s = sheet(nx, ny);
        if (s.count(3) != nx * ny) std::abort();
      });
    });
    const bench::Sample raw = bench::median_of(reps, [&] {
      return bench::seconds_of([&] {
        Map map;
        if (raw_cgal_sheet(nx, ny, map) != static_cast<std::size_t>(24 * nx * ny)) std::abort();
        const auto cells = map.count_all_cells();  // the same complex as topocoll's
        if (static_cast<CellId>(cells[0]) != 2 * (nx + 1) * (ny + 1) ||
            static_cast<CellId>(cells[2]) != 2 * nx * ny + nx * (ny + 1) + (nx + 1) * ny)
          std::abort();
      });
    });
    std::printf("%-10s %9.0f | %10.4f %9.3f %9.0f | %10.4f %9.3f %9.0f | %6.2f %6.2f | %s\n",
                (std::to_string(nx) + "x" + std::to_string(ny)).c_str(), cubes, ours.seconds, 1e6 * ours.seconds / cubes,
                ours.peak_bytes / cubes, raw.seconds, 1e6 * raw.seconds / cubes, raw.peak_bytes / cubes,
                ours.seconds / raw.seconds, ours.peak_bytes / raw.peak_bytes,
                nx * ny >= 1000000 ? (ours.seconds < 10 && ours.peak_bytes < 3e9 && ours.seconds / raw.seconds <= 2 ? "met: <10 s, <3 GB, <=2x CGAL" : "NOT met: <10 s, <3 GB, <=2x CGAL") : "");
    std::fflush(stdout);
  }
  return 0;
}
