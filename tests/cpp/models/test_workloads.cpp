// The workloads: init_0 by fusion, the paper's springs as transformations
// against the built-in integrator, Game of Life, diffusion.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <set>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;

TEST_CASE("init_0 adds the mechanics fields by fusion and keeps the positions") {
  Complex c = sheet(3, 2);
  const std::vector<double> px(c.field(0, "px").values<const double>().begin(),
                               c.field(0, "px").values<const double>().end());
  REQUIRE_FALSE(c.fields(0).contains("m"));
  const CompiledTransformation init(models::init_vertices(3), c);
  REQUIRE(init.created_fields().size() == 7);
  const ApplyResult r = apply(c, init);
  REQUIRE(r.applied == std::vector<std::int64_t>{c.count(0)});
  for (const char* f : {"m", "vx", "vy", "vz", "ax", "ay", "az"}) {
    INFO(f);
    REQUIRE(c.fields(0).get(f).count_present() == static_cast<std::size_t>(c.count(0)));
  }
  for (CellId v = 0; v < c.count(0); ++v) {
    REQUIRE(std::get<double>(c.values().get(0, v, "m")) == 1.0);
    REQUIRE(std::get<double>(c.values().get(0, v, "vz")) == 0.0);
    REQUIRE(std::get<double>(c.values().get(0, v, "px")) == px[static_cast<std::size_t>(v)]);
  }
  // The other dimensions get nothing.
  REQUIRE(c.fields(1).empty());
  testing::require_valid(c, {24, 46, 29, 6});
}

TEST_CASE("init_1 finds the ends of every edge with a facesfold") {
  Complex c = sheet(2, 1);
  const CompiledTransformation init(models::init_edges(3), c);
  apply(c, init);
  for (CellId e = 0; e < c.count(1); ++e) {
    const auto ends = c.faces(1, e);
    REQUIRE(std::get<CellRef>(c.values().get(1, e, "vi")) == CellRef{0, ends[0]});
    REQUIRE(std::get<CellRef>(c.values().get(1, e, "vj")) == CellRef{0, ends[1]});
    REQUIRE(std::get<double>(c.values().get(1, e, "L0")) == Approx(1.0).epsilon(1e-15));
    REQUIRE(std::get<double>(c.values().get(1, e, "k")) == 10.0);
  }
}

namespace {

/// A sheet whose sides rest at unit length, its vertices disturbed.
Complex shaken_sheet(CellId nx, CellId ny, double shake) {
  Complex c = sheet(nx, ny);
  models::declare_mechanics_records(c.values(), 3);
  apply(c, CompiledTransformation(models::init_vertices(3), c));
  ApplyOptions o;
  o.parameters = {{"k", 10.0}, {"mu", 0.5}};
  apply(c, CompiledTransformation(models::init_edges(3), c), o);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-shake, shake);
  for (const char* name : {"px", "py", "pz"})
    for (double& x : c.field(0, name).values<double>()) x += u(rng);
  return c;
}

std::vector<double> column(const Complex& c, int d, const char* name) {
  auto v = c.field(d, name).values<const double>();
  return {v.begin(), v.end()};
}

}  // namespace

TEST_CASE("update_spring + integration as transformations agree with the built-in paper_euler to 1e-12") {
  Complex rules = shaken_sheet(4, 2, 0.2);
  Complex builtin = rules.copy();
  const CompiledTransformation spring(models::update_spring(3), rules);
  const CompiledTransformation integrate(models::integration(3), rules);
  INFO(spring.explain() << integrate.explain());

  MechanicsOptions o;
  o.springs.sides = {10.0, 0.5};
  o.springs.with_diagonals = false;
  o.springs.rest_start_field = "L0";
  o.integrator.integrator = Integrator::paper_euler;
  o.integrator.set_dt(0.01);
  o.threads = 1;
  Mechanics mechanics(builtin, o);

  Loop loop(rules);
  loop.add(spring).add(integrate);
  const int steps = 400;
  for (int s = 0; s < steps; ++s) mechanics.step();
  const std::vector<std::int64_t> applied = loop.run(steps);
  REQUIRE(applied == std::vector<std::int64_t>{steps * rules.count(1), steps * rules.count(0)});
  double moved = 0;
  const Complex start = shaken_sheet(4, 2, 0.2);
  for (const char* f : {"px", "py", "pz", "vx", "vy", "vz"}) {
    const auto a = column(rules, 0, f), b = column(builtin, 0, f), s0 = column(start, 0, f);
    for (std::size_t v = 0; v < a.size(); ++v) {
      INFO(f << " of vertex " << v);
      REQUIRE(std::abs(a[v] - b[v]) <= 1e-12);
      moved = std::max(moved, std::abs(a[v] - s0[v]));
    }
  }
  REQUIRE(moved > 1e-2);  // the springs did work: the comparison is not vacuous
}

namespace {

// Face (i, j) of grid(nx, ny) has id i ny + j.
std::set<std::pair<int, int>> living(const Complex& c, CellId ny) {
  std::set<std::pair<int, int>> out;
  auto alive = c.field(2, "alive").values<const std::uint8_t>();
  for (CellId f = 0; f < c.count(2); ++f)
    if (alive[static_cast<std::size_t>(f)]) out.emplace(static_cast<int>(f / ny), static_cast<int>(f % ny));
  return out;
}

Complex life_grid(CellId nx, CellId ny, const std::set<std::pair<int, int>>& cells) {
  Complex c = grid(nx, ny);
  c.fields(2).add("alive", FieldType::boolean());
  for (auto [i, j] : cells) c.values().set(2, i * ny + j, "alive", true);
  return c;
}

/// A plain Life step on an nx x ny board without wrap-around.
std::set<std::pair<int, int>> life_step(const std::set<std::pair<int, int>>& cells, int nx, int ny) {
  std::set<std::pair<int, int>> out;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      int n = 0;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          if ((di || dj) && cells.count({i + di, j + dj})) ++n;
      if (n == 3 || (n == 2 && cells.count({i, j}))) out.emplace(i, j);
    }
  return out;
}

}  // namespace

TEST_CASE("Game of Life: a blinker has period 2") {
  const std::set<std::pair<int, int>> horizontal{{4, 5}, {5, 5}, {6, 5}}, vertical{{5, 4}, {5, 5}, {5, 6}};
  Complex c = life_grid(11, 11, horizontal);
  const CompiledTransformation life(models::game_of_life(), c);
  for (int s = 1; s <= 6; ++s) {
    apply(c, life);
    REQUIRE(living(c, 11) == (s % 2 ? vertical : horizontal));
  }
}

TEST_CASE("Game of Life: a glider moves one cell diagonally every 4 steps") {
  const std::set<std::pair<int, int>> glider{{1, 0}, {2, 1}, {0, 2}, {1, 2}, {2, 2}};
  const int nx = 16, ny = 14;
  Complex c = life_grid(nx, ny, glider);
  const CompiledTransformation life(models::game_of_life(), c);
  std::set<std::pair<int, int>> reference = glider;
  for (int s = 1; s <= 32; ++s) {
    apply(c, life);
    reference = life_step(reference, nx, ny);
    INFO("step " << s);
    REQUIRE(living(c, ny) == reference);
    if (s % 4 == 0) {
      std::set<std::pair<int, int>> moved;
      for (auto [i, j] : glider) moved.emplace(i + s / 4, j + s / 4);
      REQUIRE(living(c, ny) == moved);
    }
  }
}

TEST_CASE("diffusion by a neighborsfold on a ring conserves the total") {
  Complex c = ring(24);
  c.fields(2).add("u", FieldType::float64());
  auto u = c.field(2, "u").values<double>();
  double total = 0;
  for (std::size_t f = 0; f < u.size(); ++f) total += u[f] = f == 3 ? 10.0 : 0.1 * static_cast<double>(f % 5);
  const CompiledTransformation diffuse(models::diffusion(2, 1), c);
  ApplyOptions o;
  o.iterations = 500;
  o.parameters = {{"rate", 0.25}};
  apply(c, diffuse, o);
  auto after = c.field(2, "u").values<const double>();
  double sum = 0, lo = 1e300, hi = -1e300;
  for (double x : after) {
    sum += x;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  REQUIRE(std::abs(sum - total) <= 1e-12 * total);
  REQUIRE(hi - lo < 1e-3);  // it did diffuse: nearly uniform after 500 steps
  REQUIRE(lo == Approx(total / 24).epsilon(1e-3));
}

TEST_CASE("pairwise diffusion on a line: random non-overlapping pairs exchange, the total is kept") {
  Complex c = line(40);
  c.fields(0).add("u", FieldType::float64());
  auto u = c.field(0, "u").values<double>();
  for (std::size_t v = 0; v < u.size(); ++v) u[v] = v < 20 ? 1.0 : 0.0;
  // x, y => x + {u = x.u + r (y.u - x.u)}, y + {u = y.u + r (x.u - y.u)}
  Transformation t;
  t.name = "exchange";
  t.n = 0;
  t.p = 1;
  t.parameters = {{"r", 0.5}};
  Rule rule;
  rule.pattern = {any("x"), any("y")};
  const Expr x = field(0, "u"), y = field(1, "u");
  rule.replacement = {Replacement::fuse_with({{"u", x + parameter("r") * (y - x)}}),
                      Replacement::fuse_with({{"u", y + parameter("r") * (x - y)}})};
  t.rules = {rule};
  const CompiledTransformation exchange(t, c);
  ApplyOptions o;
  o.iterations = 2000;
  o.seed = 11;
  const ApplyResult r = apply(c, exchange, o);
  // A maximal set of disjoint pairs on a path of 40 vertices has 14 to 20 pairs.
  REQUIRE(r.applied[0] >= 2000 * 14);
  REQUIRE(r.applied[0] <= 2000 * 20);
  double sum = 0;
  for (double v : c.field(0, "u").values<const double>()) {
    sum += v;
    REQUIRE(std::abs(v - 0.5) < 0.05);
  }
  REQUIRE(sum == Approx(20.0).epsilon(1e-13));
}
