#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <numeric>

#include "topocoll/scene/growth_scene.hpp"

using namespace topocoll;

namespace {

/// A row of F quads: F cells, 3F + 1 edges, 2F + 2 vertices.
Counts row_counts(CellId F) {
  return Counts{2 * F + 2, 3 * F + 1, F, 0};
}

double vertex_mass(const Complex& c) {
  const auto m = c.field(0, "m").values<const double>();
  return std::accumulate(m.begin(), m.end(), 0.0);
}

GrowthOptions fast_growth() {
  GrowthOptions o;
  o.initial_cells = 3;
  o.growth_rate = 0.2;
  o.divide_every = 20;
  return o;
}

}  // namespace

TEST_CASE("a row of cells grows and divides, staying a valid row of quads") {
  GrowthScene scene(fast_growth());
  Complex& c = scene.complex();
  REQUIRE(c.counts() == row_counts(3));
  REQUIRE(scene.mass() == 3.0);
  REQUIRE(vertex_mass(c) == Approx(3.0));
  std::int64_t batches = 0;
  while (scene.cells() < 48) {
    // Cells gain mass as they grow; a division must neither add nor lose any. The
    // growth update (every 10 steps) never falls on a division step here (every 20)
    // unless both are due: then compare with the mass grown, read after growth.
    const double before = scene.mass();
    const std::int64_t divided = scene.step();
    if (divided == 0) {
      REQUIRE(scene.mass() >= before);
      continue;
    }
    ++batches;
    const CellId F = scene.cells();
    REQUIRE(c.counts() == row_counts(F));
    REQUIRE(c.is_valid());
    REQUIRE(c.betti() == std::vector<CellId>{1, 0, 0});
    REQUIRE(scene.stats().mass_before_division == Approx(scene.mass()).epsilon(1e-14));
    REQUIRE(vertex_mass(c) == Approx(scene.mass()).epsilon(1e-12));
    // Every cell stays a quad with two growing edges.
    const auto view = c.view();
    const auto grows = c.field(1, "grows").values<const std::uint8_t>();
    for (std::size_t f = 0; f < static_cast<std::size_t>(F); ++f) {
      const auto edges = view->faces(2).row(f);
      REQUIRE(edges.size() == 4);
      int growing = 0;
      for (Index e : edges) growing += grows[static_cast<std::size_t>(e)];
      REQUIRE(growing == 2);
    }
    // The lateral edges, old and new, rest at the cell height.
    const auto L0 = c.field(1, "L0").values<const double>();
    for (std::size_t e = 0; e < L0.size(); ++e)
      if (!grows[e]) REQUIRE(L0[e] == 1.0);
  }
  REQUIRE(batches >= 4);
  REQUIRE(scene.stats().divisions == scene.cells() - 3);
  REQUIRE(scene.stats().division_batches == batches);
  // The cells spread their rates, so they do not all divide in one batch.
  REQUIRE(batches > 4);
}

TEST_CASE("a division halves the rest length of the cut edges and the mass of the cell") {
  GrowthOptions o;
  o.initial_cells = 1;
  o.growth_rate = 0.5;
  o.rate_spread = 0;
  o.divide_every = 1;
  GrowthScene scene(o);
  while (scene.step() == 0) REQUIRE(scene.mechanics().steps() < 100000);
  Complex& c = scene.complex();
  REQUIRE(c.counts() == row_counts(2));
  const auto mass = c.field(2, "mass").values<const double>();
  // The mother grew by about the factor its area did (2), and the daughters share it.
  REQUIRE(mass[0] == mass[1]);
  REQUIRE(mass[0] + mass[1] == Approx(scene.stats().mass_before_division).epsilon(1e-15));
  REQUIRE(mass[0] + mass[1] == Approx(2.0).epsilon(0.25));
  // The four growing halves rest at the same length: half of the grown side.
  const auto L0 = c.field(1, "L0").values<const double>();
  const auto grows = c.field(1, "grows").values<const std::uint8_t>();
  std::vector<double> halves;
  for (std::size_t e = 0; e < L0.size(); ++e)
    if (grows[e]) halves.push_back(L0[e]);
  REQUIRE(halves.size() == 4);
  for (double h : halves) REQUIRE(h == halves[0]);
  REQUIRE(halves[0] > 0.9);
  REQUIRE(halves[0] < 1.2);
  // The cell area exceeded 2: the grown side exceeded about 2 a.
  REQUIRE(scene.mechanics().time() == Approx(std::log(2.0) / 0.5).epsilon(0.3));
}

TEST_CASE("growth gives the same tissue for any thread count") {
  GrowthOptions o = fast_growth();
  o.threads = 1;
  GrowthScene one(o);
  o.threads = 2;
  GrowthScene two(o);
  for (int i = 0; i < 1500; ++i) {
    one.step();
    two.step();
  }
  REQUIRE(one.cells() > 3);
  REQUIRE(one.complex().counts() == two.complex().counts());
  for (const char* f : {"px", "py", "vx", "vy"}) {
    const auto a = one.complex().field(0, f).values<const double>();
    const auto b = two.complex().field(0, f).values<const double>();
    REQUIRE(std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
  }
}

TEST_CASE("growth options are checked") {
  auto bad = [](auto change) {
    GrowthOptions o;
    change(o);
    return o;
  };
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.initial_cells = 0; })), ValueError);
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.division_area = 1.0; })), ValueError);
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.growth_rate = -0.1; })), ValueError);
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.rate_spread = 1.0; })), ValueError);
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.k = NAN; })), ValueError);
  REQUIRE_THROWS_AS(GrowthScene(bad([](GrowthOptions& o) { o.divide_every = 0; })), ValueError);
  GrowthScene scene(GrowthOptions{});
  REQUIRE_THROWS_AS(scene.run({}), ValueError);
}
