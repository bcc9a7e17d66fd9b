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
#include "raw_cgal.hpp"
#include "topocoll/complex/builders.hpp"

using namespace topocoll;
using Map = detail::Lcc<3>;
using Dart = Map::Dart_handle;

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
  std::printf(
      "Building the sheet of nx x ny cubes: topocoll::sheet vs raw CGAL (make_hexahedron + sew<3>),\n");
  std::printf("same LCC type with an id attribute per cell. Medians of %d runs, each in its own process.\n\n",
              repeats);
  std::printf("%-10s %9s | %10s %9s %9s | %10s %9s %9s | %6s %6s | %s\n", "sheet", "cubes", "topocoll s",
              "us/cube", "B/cube", "CGAL s", "us/cube", "B/cube", "t/CGAL", "m/CGAL", "goal (1000x1000)");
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
        if (bench::raw_cgal_sheet(nx, ny, map, false) != static_cast<std::size_t>(24 * nx * ny)) std::abort();
        const auto cells = map.count_all_cells();  // the same complex as topocoll's
        if (static_cast<CellId>(cells[0]) != 2 * (nx + 1) * (ny + 1) ||
            static_cast<CellId>(cells[2]) != 2 * nx * ny + nx * (ny + 1) + (nx + 1) * ny)
          std::abort();
      });
    });
    std::printf("%-10s %9.0f | %10.4f %9.3f %9.0f | %10.4f %9.3f %9.0f | %6.2f %6.2f | %s\n",
                (std::to_string(nx) + "x" + std::to_string(ny)).c_str(), cubes, ours.seconds,
                1e6 * ours.seconds / cubes, ours.peak_bytes / cubes, raw.seconds, 1e6 * raw.seconds / cubes,
                raw.peak_bytes / cubes, ours.seconds / raw.seconds, ours.peak_bytes / raw.peak_bytes,
                nx * ny >= 1000000
                    ? (ours.seconds < 10 && ours.peak_bytes < 3e9 && ours.seconds / raw.seconds <= 2
                           ? "met: <10 s, <3 GB, <=2x CGAL"
                           : "NOT met: <10 s, <3 GB, <=2x CGAL")
                    : "");
    std::fflush(stdout);
  }
  return 0;
}
