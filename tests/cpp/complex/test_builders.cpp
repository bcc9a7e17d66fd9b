#include <cmath>
#include <limits>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/fibers.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {
Counts sheet_counts(CellId nx, CellId ny) {
  return {2 * (nx + 1) * (ny + 1), 2 * nx * (ny + 1) + 2 * (nx + 1) * ny + (nx + 1) * (ny + 1),
          2 * nx * ny + nx * (ny + 1) + (nx + 1) * ny, nx * ny};
}
Counts ring_of_cubes_counts(CellId n, CellId ny) {
  return {2 * n * (ny + 1), 2 * n * (ny + 1) + 2 * n * ny + n * (ny + 1), 2 * n * ny + n * (ny + 1) + n * ny,
          n * ny};
}
}  // namespace

TEST_CASE("sheet 20x2 has the documented counts") {
  Complex s = sheet(20, 2);
  require_valid(s, {126, 267, 182, 40});
  const Fibers diagonals = face_diagonals(*s.view());
  REQUIRE(diagonals.ends.size() == 364);
  REQUIRE(s.count(1) + static_cast<CellId>(diagonals.ends.size()) == 631);
}

TEST_CASE("sheet counts at several sizes") {
  for (auto [nx, ny] : {std::pair<CellId, CellId>{1, 1}, {2, 1}, {1, 3}, {5, 4}, {17, 9}}) {
    INFO("sheet " << nx << "x" << ny);
    Complex s = sheet(nx, ny);
    require_valid(s, sheet_counts(nx, ny));
    REQUIRE(face_diagonals(*s.view()).ends.size() == 2 * static_cast<std::size_t>(s.count(2)));
  }
}

TEST_CASE("sheet vertices sit at (i a, j a, k a) with x slowest") {
  const double a = 0.5;
  Complex s = sheet(3, 2, a);
  auto px = s.field(0, "px").values<double>();
  auto py = s.field(0, "py").values<double>();
  auto pz = s.field(0, "pz").values<double>();
  for (CellId i = 0; i <= 3; ++i)
    for (CellId j = 0; j <= 2; ++j)
      for (CellId k = 0; k < 2; ++k) {
        const auto v = static_cast<std::size_t>((i * 3 + j) * 2 + k);
        REQUIRE(px[v] == i * a);
        REQUIRE(py[v] == j * a);
        REQUIRE(pz[v] == k * a);
      }
  // Every side edge has length a and every diagonal a sqrt(2).
  auto view = s.view();
  for (std::size_t e = 0; e < view->faces(1).rows(); ++e) {
    auto ends = view->faces(1).row(e);
    const auto u = static_cast<std::size_t>(ends[0]), w = static_cast<std::size_t>(ends[1]);
    REQUIRE(std::hypot(px[u] - px[w], py[u] - py[w], pz[u] - pz[w]) == Approx(a));
  }
  for (auto [u, w] : face_diagonals(*view).ends)
    REQUIRE(std::hypot(px[u] - px[w], py[u] - py[w], pz[u] - pz[w]) == Approx(a * std::sqrt(2.0)));
}

TEST_CASE("closed_ring_of_cubes is the sheet closed into a tube") {
  Complex r = closed_ring_of_cubes(20, 2);
  require_valid(r, {120, 260, 180, 40});
  for (auto [n, ny] : {std::pair<CellId, CellId>{3, 1}, {4, 3}, {12, 2}}) {
    INFO("ring of cubes " << n << "x" << ny);
    require_valid(closed_ring_of_cubes(n, ny), ring_of_cubes_counts(n, ny));
  }
  // Positions of the wedge geometry: the basal radius is R, the apical R - a.
  const double R = 20.0 / (2.0 * 3.14159265358979323846);
  auto px = r.field(0, "px").values<double>();
  auto pz = r.field(0, "pz").values<double>();
  for (std::size_t v = 0; v < px.size(); ++v) {
    const double radius = std::hypot(px[v], pz[v] - R);
    REQUIRE((std::abs(radius - R) < 1e-12 || std::abs(radius - (R - 1.0)) < 1e-12));
  }
}

TEST_CASE("grid, ring and line counts") {
  for (auto [nx, ny] : {std::pair<CellId, CellId>{1, 1}, {3, 2}, {10, 7}}) {
    INFO("grid " << nx << "x" << ny);
    require_valid(grid(nx, ny), {(nx + 1) * (ny + 1), nx * (ny + 1) + (nx + 1) * ny, nx * ny, 0});
  }
  for (CellId n : {3, 4, 20, 101}) {
    INFO("ring " << n);
    require_valid(ring(n), {2 * n, 3 * n, n, 0});
  }
  for (CellId n : {1, 2, 10}) {
    INFO("line " << n);
    require_valid(line(n), {n, n - 1, 0, 0});
  }
}

TEST_CASE("builders reject zero, negative and absurd sizes") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(sheet(0, 2), ValueError);
  CHECK_THROWS_AS(sheet(2, -1), ValueError);
  CHECK_THROWS_AS(sheet(1000000, 1000000), ValueError);
  CHECK_THROWS_AS(sheet(2, 2, 0.0), ValueError);
  CHECK_THROWS_AS(sheet(2, 2, nan), ValueError);
  CHECK_THROWS_AS(sheet(2, 2, -1.0), ValueError);
  CHECK_THROWS_AS(closed_ring_of_cubes(2, 2), ValueError);
  CHECK_THROWS_AS(grid(0, 1), ValueError);
  CHECK_THROWS_AS(grid(3000000, 3000000), ValueError);
  CHECK_THROWS_AS(ring(2), ValueError);
  CHECK_THROWS_AS(line(0), ValueError);
  CHECK_THROWS_AS(line(5, std::numeric_limits<double>::infinity()), ValueError);
  CHECK_THROWS_WITH(sheet(0, 2), Catch::Contains("nx = 0"));
}
