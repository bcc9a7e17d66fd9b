// precision = float32: the explicit schemes in single precision, bit-identical for
// any thread count, close to float64, their state copied to the float64 fields.
#include <catch2/catch.hpp>

#include <cmath>

#include "dynamics/helpers.hpp"
#include "topocoll/core/error.hpp"

using namespace topocoll;
using namespace topocoll::testing;

namespace {

const std::vector<Integrator> explicit_schemes = {Integrator::paper_euler, Integrator::euler,
                                                  Integrator::symplectic_euler, Integrator::verlet,
                                                  Integrator::rk4};

/// A 30 x 30 sheet at rest, its heights disturbed; velocities follow the positions.
Complex wavy_sheet() {
  Complex s = sheet(30, 30);
  set_rest_lengths_to_current(s, "L0");
  auto pz = s.field(0, "pz").values<double>();
  for (std::size_t i = 0; i < pz.size(); ++i) pz[i] += 0.05 * std::sin(0.37 * double(i));
  return s;
}

std::vector<double> state_after(Complex& s, Integrator integrator, Precision precision, int threads,
                                int steps) {
  MechanicsOptions o = resting_springs(integrator, 0.01, 10.0, 2.0);
  o.threads = threads;
  o.precision = precision;
  Mechanics m(s, o);
  Mechanics::Run run;
  run.max_steps = steps;
  m.run(run);
  std::vector<double> state = positions(s);
  for (const char* v : {"vx", "vy", "vz"}) {
    auto x = s.field(0, v).values<double>();
    state.insert(state.end(), x.begin(), x.end());
  }
  return state;
}

bool all_float(const std::vector<double>& xs) {
  for (double x : xs)
    if (static_cast<double>(static_cast<float>(x)) != x) return false;
  return true;
}

}  // namespace

TEST_CASE("float32: bit-identical on 1, 2 and 3 threads, within float rounding of float64") {
  for (Integrator integrator : explicit_schemes) {
    INFO(name(integrator));
    std::vector<double> reference;
    for (int threads : {1, 2, 3}) {
      Complex s = wavy_sheet();
      const std::vector<double> state = state_after(s, integrator, Precision::float32, threads, 40);
      if (reference.empty())
        reference = state;
      else
        REQUIRE(state == reference);
    }
    // The fields hold the float32 state exactly, and it is not the float64 one.
    CHECK(all_float(reference));
    Complex d = wavy_sheet();
    const std::vector<double> twin = state_after(d, integrator, Precision::float64, 1, 40);
    CHECK_FALSE(all_float(twin));
    CHECK(max_distance(reference, twin) > 0);
    CHECK(max_distance(reference, twin) < 1e-4);  // coordinates up to 30: float spacing 2e-6
  }
}

TEST_CASE("float32: the fields are the state between calls, and callbacks see every step") {
  Complex s = wavy_sheet();
  MechanicsOptions o = resting_springs(Integrator::symplectic_euler, 0.01, 10.0, 2.0);
  o.precision = Precision::float32;
  Mechanics m(s, o);
  m.step();
  // A value written into a field between calls is the state the next call starts from.
  s.field(0, "px").values<double>()[5] += 0.25;
  const double moved = s.field(0, "px").values<double>()[5];
  m.step();
  CHECK(std::abs(s.field(0, "px").values<double>()[5] - moved) < 0.01);
  // The stop callback reads the fields after each step.
  std::vector<double> seen;
  Mechanics::Run run;
  run.max_steps = 5;
  run.stop = [&](const Mechanics&) {
    seen.push_back(s.field(0, "pz").values<double>()[7]);
    return false;
  };
  m.run(run);
  REQUIRE(seen.size() == 5);
  for (std::size_t k = 1; k < seen.size(); ++k) CHECK(seen[k] != seen[k - 1]);
  CHECK(seen.back() == s.field(0, "pz").values<double>()[7]);
}

TEST_CASE("float32: a topology change between runs is followed") {
  Complex s = sheet(4, 1);
  set_rest_lengths_to_current(s, "L0");
  MechanicsOptions o = resting_springs(Integrator::verlet, 0.01, 10.0, 1.0);
  o.precision = Precision::float32;
  Mechanics m(s, o);
  m.step();
  s.sew(0, 4 * 5, 0, 16);  // glue the two end faces
  m.step();
  REQUIRE(m.network().springs() == s.count(1) + 2 * s.count(2));
  for (double x : s.field(0, "px").values<double>()) REQUIRE(std::isfinite(x));
  CHECK(s.is_valid());
}

TEST_CASE("float32 is refused for implicit_euler and dopri5, and unknown precisions by name") {
  for (Integrator integrator : {Integrator::implicit_euler, Integrator::dopri5}) {
    Complex c = shaken_cube(0.1);
    MechanicsOptions o = resting_springs(integrator, 0.01);
    o.precision = Precision::float32;
    CHECK_THROWS_AS(Mechanics(c, o), ValueError);
  }
  CHECK(parse_precision("float32") == Precision::float32);
  CHECK_THROWS_AS(parse_precision("half"), ValueError);
}

TEST_CASE("float32: a non-finite state stops the run with the vertex named") {
  Complex c = shaken_cube(0.3);
  MechanicsOptions o = resting_springs(Integrator::symplectic_euler, 0.5, 1e6);
  o.precision = Precision::float32;
  Mechanics m(c, o);
  Mechanics::Run run;
  run.max_steps = 2000;
  CHECK_THROWS_WITH(m.run(run), Catch::Contains("is not finite") && Catch::Contains("vertex"));
}
