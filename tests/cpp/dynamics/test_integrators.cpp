#include <catch2/catch.hpp>

#include <cmath>

#include "dynamics/helpers.hpp"

using namespace topocoll;
using namespace topocoll::testing;

namespace {
std::vector<double> run_to(Integrator integrator, double dt, double T, bool fixed = true) {
  Complex c = shaken_cube(0.15);
  MechanicsOptions o = resting_springs(integrator, dt, 10.0, 0.3);
  o.integrator.adaptive.fixed_step = fixed;
  o.integrator.adaptive.rtol = 1e-13;
  o.integrator.adaptive.atol = 1e-15;
  Mechanics m(c, o);
  Mechanics::Run run;
  run.until_time = T - 1e-12;
  m.run(run);
  REQUIRE(m.time() == Approx(T));
  return positions(c);
}
}  // namespace

TEST_CASE("every integrator converges at its nominal order") {
  const double T = 1.0;
  const auto reference = run_to(Integrator::dopri5, 0.01, T, false);  // adaptive, rtol 1e-13
  for (Integrator integrator : all_integrators()) {
    const double dt = integrator == Integrator::dopri5 ? 0.0125 : integrator == Integrator::rk4 ? 0.05 : 0.01;
    const double e1 = max_distance(run_to(integrator, dt, T), reference);
    const double e2 = max_distance(run_to(integrator, dt / 2, T), reference);
    const double observed = std::log2(e1 / e2);
    INFO(name(integrator) << ": errors " << e1 << ", " << e2 << ", observed order " << observed);
    REQUIRE(std::abs(observed - order(integrator)) < 0.35);
  }
}

TEST_CASE("linear momentum is conserved to rounding without drag") {
  for (Integrator integrator : all_integrators()) {
    Complex c = shaken_cube(0.2);
    MechanicsOptions o = resting_springs(integrator, 0.01, 10.0, 1.0);
    o.integrator.implicit_euler.cg_tolerance = 1e-15;  // implicit_euler conserves it to the solve's tolerance
    Mechanics m(c, o);
    auto vx = c.field(0, "vx").values<double>();
    auto vy = c.field(0, "vy").values<double>();
    for (std::size_t i = 0; i < vx.size(); ++i) {
      vx[i] = 0.1 * double(i) - 0.3;
      vy[i] = 0.05 * double(i * i % 5);
    }
    const Diagnostics before = m.diagnostics();
    for (int s = 0; s < 300; ++s) m.step();
    const Diagnostics after = m.diagnostics();
    INFO(name(integrator));
    for (int k = 0; k < 3; ++k)
      REQUIRE(std::abs(after.momentum[static_cast<std::size_t>(k)] -
                       before.momentum[static_cast<std::size_t>(k)]) < 1e-12);
  }
}

TEST_CASE("undamped symplectic schemes keep the energy error bounded over 10^6 steps") {
  for (Integrator integrator : {Integrator::symplectic_euler, Integrator::verlet}) {
    Complex c = shaken_cube(0.2);
    Mechanics m(c, resting_springs(integrator, 0.01, 10.0, 0.0));
    const double E0 = m.diagnostics().energy();
    double worst = 0, early = 0, late = 0;
    const int steps = 1000000, probe = 100, window = steps / 10;
    int n_early = 0, n_late = 0;
    for (int s = 1; s <= steps; ++s) {
      m.step();
      if (s % probe) continue;
      const double E = m.diagnostics().energy();
      worst = std::max(worst, std::abs(E - E0) / E0);
      if (s <= window) {
        early += E;
        ++n_early;
      } else if (s > steps - window) {
        late += E;
        ++n_late;
      }
    }
    const double drift = std::abs(late / n_late - early / n_early) / E0;
    INFO(name(integrator) << ": largest relative energy error " << worst << ", drift " << drift);
    REQUIRE(worst < (integrator == Integrator::verlet ? 1e-3 : 3e-2));
    REQUIRE(drift < 1e-3);
  }
}

TEST_CASE("stiff springs: implicit_euler comes to rest, explicit schemes stop with a clear error") {
  auto stiff = [](Integrator integrator) {
    Complex c = shaken_cube(0.1);
    MechanicsOptions o = resting_springs(integrator, 0.01, 1e6, 1.0);  // k/m = 10^6
    return std::make_pair(std::move(c), o);
  };
  {
    // Bounded, and the shape at rest: the linearised step leaves some rigid rotation
    // (its transverse stiffness is not torque-free), which decays but slowly.
    auto [c, o] = stiff(Integrator::implicit_euler);
    Mechanics m(c, o);
    double largest = 0, kinetic = 1e300;
    for (int s = 1; s <= 2000; ++s) {
      m.step();
      for (double x : c.field(0, "px").values<double>()) largest = std::max(largest, std::abs(x));
      if (s % 500 == 0) {
        const Diagnostics d = m.diagnostics();
        REQUIRE(d.kinetic < kinetic);
        kinetic = d.kinetic;
        REQUIRE(d.potential < 1e-4);
      }
    }
    REQUIRE(largest < 2.0);
  }
  {
    // In a viscous medium (Odell's cells) it comes to rest completely.
    auto [c, o] = stiff(Integrator::implicit_euler);
    o.springs.drag = 1.0;
    Mechanics m(c, o);
    for (int s = 0; s < 2000; ++s) m.step();
    REQUIRE(m.diagnostics().kinetic < 1e-12);
    REQUIRE(m.diagnostics().potential < 1e-12);
  }
  for (Integrator integrator : {Integrator::paper_euler, Integrator::euler, Integrator::symplectic_euler,
                                Integrator::verlet, Integrator::rk4}) {
    auto [c, o] = stiff(integrator);
    Mechanics m(c, o);
    INFO(name(integrator));
    bool stopped = false;
    try {
      for (int s = 0; s < 100000; ++s) m.step();
    } catch (const NumericalError& e) {
      stopped = true;
      const std::string what = e.what();
      REQUIRE_THAT(what,
                   Catch::Contains("step ") && Catch::Contains("vertex ") && Catch::Contains("not finite"));
    }
    REQUIRE(stopped);
  }
}

TEST_CASE("an inverted cube stays finite and comes to rest") {
  Complex c = sheet(1, 1);
  set_rest_lengths_to_current(c, "L0");
  // Push vertex 0 through the cube, past the centre.
  c.field(0, "px").values<double>()[0] = 0.8;
  c.field(0, "py").values<double>()[0] = 0.8;
  c.field(0, "pz").values<double>()[0] = 0.8;
  for (Integrator integrator :
       {Integrator::implicit_euler, Integrator::rk4, Integrator::verlet, Integrator::dopri5}) {
    Complex copy = c.copy();
    Mechanics m(copy, resting_springs(integrator, 0.01, 10.0, 2.0));
    const double E0 = m.diagnostics().energy();
    for (int s = 0; s < 3000; ++s) m.step();
    const Diagnostics d = m.diagnostics();
    INFO(name(integrator));
    REQUIRE(std::isfinite(d.energy()));
    REQUIRE(d.energy() < E0);
    REQUIRE(d.kinetic < 1e-6);
  }
}

TEST_CASE("a global viscous drag slows free masses exponentially") {
  Complex l = line(2, 1.0);
  MechanicsOptions o;
  o.springs.sides = {0.0, 0.0};
  o.springs.drag = 0.5;
  o.integrator.integrator = Integrator::rk4;
  o.integrator.set_dt(0.001);
  Mechanics m(l, o);
  l.field(0, "vx").values<double>()[0] = 1.0;
  for (int s = 0; s < 1000; ++s) m.step();
  REQUIRE(l.field(0, "vx").values<double>()[0] == Approx(std::exp(-0.5)).epsilon(1e-9));
}

TEST_CASE("results are bit-identical for any number of threads") {
  for (Integrator integrator : all_integrators()) {
    std::vector<double> reference;
    for (int threads : {1, 2, 3}) {
      Complex s = sheet(80, 80);
      set_rest_lengths_to_current(s, "L0");
      auto pz = s.field(0, "pz").values<double>();
      for (std::size_t i = 0; i < pz.size(); ++i) pz[i] += 0.01 * std::sin(0.37 * double(i));
      MechanicsOptions o = resting_springs(integrator, 0.01, 10.0, 2.0);
      o.threads = threads;
      Mechanics m(s, o);
      for (int step = 0; step < 10; ++step) m.step();
      std::vector<double> state = positions(s);
      for (const char* v : {"vx", "vy", "vz"}) {
        auto x = s.field(0, v).values<double>();
        state.insert(state.end(), x.begin(), x.end());
      }
      INFO(name(integrator) << " with " << threads << " threads");
      if (reference.empty())
        reference = state;
      else
        REQUIRE(state == reference);
    }
  }
}

TEST_CASE("the mechanics follows a topology change") {
  Complex s = sheet(4, 1);
  set_rest_lengths_to_current(s, "L0");
  Mechanics m(s, resting_springs(Integrator::verlet, 0.01, 10.0, 1.0));
  m.step();
  REQUIRE(m.network().springs() == s.count(1) + 2 * s.count(2));
  s.sew(0, 4 * 5, 0, 16);  // glue the two end faces
  m.step();
  REQUIRE(m.network().topology_version == s.topology_version());
  REQUIRE(m.network().springs() == s.count(1) + 2 * s.count(2));
  for (double x : s.field(0, "px").values<double>()) REQUIRE(std::isfinite(x));
}

TEST_CASE("the stability table, computed from each scheme's one-step map") {
  const double w = 10.0;
  auto limit = [&](Integrator i, double zeta) { return stable_dt(i, StiffestMode{w, zeta}) * w; };
  // Undamped, the map's eigenvalues sit on the unit circle up to the limit, where they
  // meet (a defective map, whose powers grow slowly): found within 0.1%, below it.
  for (auto [integrator, exact] :
       {std::pair{Integrator::symplectic_euler, 2.0}, std::pair{Integrator::verlet, 2.0},
        std::pair{Integrator::rk4, 2 * std::sqrt(2.0)}}) {
    CHECK(limit(integrator, 0) == Approx(exact).epsilon(1e-3));
    CHECK(limit(integrator, 0) <= exact * (1 + 1e-12));
  }
  CHECK(limit(Integrator::euler, 0) == 0);
  CHECK(limit(Integrator::paper_euler, 0) == 0);
  for (double zeta : {0.1, 1.0, 10.0}) {
    INFO(zeta);
    // Jury's conditions on symplectic Euler's 2x2 map: w h (zeta + sqrt(zeta^2 + 1)) < 2.
    CHECK(limit(Integrator::symplectic_euler, zeta) == Approx(2 / (zeta + std::sqrt(zeta * zeta + 1))));
  }
  CHECK(limit(Integrator::euler, 0.1) == Approx(0.2));  // |1 + h lambda| < 1: 2 zeta
  CHECK(std::isinf(stable_dt(Integrator::implicit_euler, StiffestMode{w, 0})));
  CHECK(std::isinf(stable_dt(Integrator::dopri5, StiffestMode{w, 0})));
}

TEST_CASE("a run beyond the table's dt stops with the table's dt in the error") {
  Complex c = line(2);
  c.field(0, "px").values<double>()[1] = 1.1;
  MechanicsOptions o;
  o.integrator.integrator = Integrator::verlet;
  o.springs.sides = {100.0, 0.0};
  o.springs.rest_start = o.springs.rest_end = 1.0;
  const double table = 2 / std::sqrt(200.0);  // one spring between two unit masses: exact
  o.integrator.set_dt(1.05 * table);
  Mechanics m(c, o);
  REQUIRE(m.stiffest_mode().omega == Approx(std::sqrt(200.0)));
  Mechanics::Run run;
  run.max_steps = 100000;
  CHECK_THROWS_WITH(m.run(run), Catch::Contains("stability table gives dt < 0.141") &&
                                    Catch::Contains("take a smaller dt") && Catch::Contains("vertex "));
}
