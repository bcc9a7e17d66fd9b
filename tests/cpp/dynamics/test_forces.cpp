#include <catch2/catch.hpp>

#include "dynamics/forces.hpp"
#include "dynamics/helpers.hpp"

using namespace topocoll;
using namespace topocoll::testing;

namespace {
detail::StateRef state_of(Complex& c) {
  detail::StateRef s;
  s.dim = 3;
  s.n = static_cast<std::size_t>(c.count(0));
  const char* p[3] = {"px", "py", "pz"};
  const char* v[3] = {"vx", "vy", "vz"};
  for (std::size_t k = 0; k < 3; ++k) {
    s.p[k] = c.field(0, p[k]).values<double>().data();
    if (!c.fields(0).contains(v[k])) c.fields(0).add(v[k], FieldType::float64());
    s.v[k] = c.field(0, v[k]).values<double>().data();
  }
  return s;
}
}  // namespace

TEST_CASE("spring forces are the negative gradient of the spring energy") {
  Complex c = shaken_cube(0.2);
  MechanicsOptions o = resting_springs(Integrator::euler, 0.01, 7.0, 0.0);
  o.springs.diagonals.k = 3.0;  // two classes of stiffness
  const SpringNetwork net = compile_springs(c, o.springs);
  REQUIRE(net.classes[0].springs == 12);
  REQUIRE(net.classes[1].springs == 12);
  detail::StateRef s = state_of(c);
  const std::size_t n = s.n;
  std::vector<double> a(3 * n);
  detail::VectorRef out{{a.data(), a.data() + n, a.data() + 2 * n}};
  const detail::MassRef unit{1.0, nullptr};
  REQUIRE(detail::accelerations(net, o.springs, s, 0.0, unit, out, 1) < 0);
  const double h = 1e-6;
  for (std::size_t k = 0; k < 3; ++k) {
    double* p = c.field(0, k == 0 ? "px" : k == 1 ? "py" : "pz").values<double>().data();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = p[i];
      p[i] = x + h;
      const double up = detail::potential_energy(net, o.springs, s, 0.0, 1);
      p[i] = x - h;
      const double down = detail::potential_energy(net, o.springs, s, 0.0, 1);
      p[i] = x;
      const double gradient = (up - down) / (2 * h);
      INFO("vertex " << i << " component " << k);
      REQUIRE(a[k * n + i] == Approx(-gradient).margin(1e-7));
    }
  }
}

TEST_CASE("a compressed spring pushes its ends apart, a stretched one pulls them together") {
  Complex l = line(2);  // a single spring along x: vertex 0 at 0, vertex 1 at 1
  MechanicsOptions o;
  o.springs.sides = {10.0, 0.0};
  o.springs.rest_start = 2.0;  // compressed: L = 1 < L0 = 2
  o.integrator.integrator = Integrator::euler;
  Mechanics m(l, o);
  m.step();
  auto vx = l.field(0, "vx").values<double>();
  REQUIRE(vx[0] < 0);  // vertex 0 pushed towards -x
  REQUIRE(vx[1] > 0);
  REQUIRE(vx[0] == -vx[1]);
  REQUIRE(vx[1] == Approx(0.01 * 10.0 * (2.0 - 1.0)));
}

TEST_CASE("a spring of zero length gives finite, opposite forces") {
  Complex l = line(2);
  l.field(0, "px").values<double>()[1] = 0.0;  // both ends at the origin
  MechanicsOptions o;
  o.springs.sides = {10.0, 1.0};
  o.springs.rest_start = 1.0;
  o.integrator.integrator = Integrator::symplectic_euler;
  Mechanics m(l, o);
  m.step();  // no velocity either: e points along +x from the lower id to the other
  auto vx = l.field(0, "vx").values<double>();
  REQUIRE(std::isfinite(vx[0]));
  REQUIRE(vx[0] < 0);  // pushed apart along the fallback direction
  REQUIRE(vx[1] > 0);
  REQUIRE(vx[0] == -vx[1]);
  // Back to one point with a relative velocity: the direction follows the velocity.
  l.field(0, "px").values<double>()[1] = l.field(0, "px").values<double>()[0];
  for (int s = 0; s < 100; ++s) m.step();
  for (double x : l.field(0, "px").values<double>()) REQUIRE(std::isfinite(x));
  REQUIRE(l.field(0, "px").values<double>()[1] - l.field(0, "px").values<double>()[0] != 0.0);
}

TEST_CASE("rest lengths ramp in time and diagonals follow their faces") {
  Complex s = sheet(2, 1);
  s.fields(1).add("target", FieldType::float64());
  auto target = s.field(1, "target").values<double>();
  for (double& t : target) t = 2.0;  // every side doubles
  SpringModel model;
  model.rest_start = 1.0;
  model.rest_end_field = "target";
  model.ramp_time = 10.0;
  const SpringNetwork net = compile_springs(s, model);
  REQUIRE(net.classes[0].start == 1.0);
  REQUIRE(net.classes[0].end == 2.0);  // uniform, stored once
  REQUIRE(net.classes[0].uniform_end);
  REQUIRE(net.classes[1].start == Approx(std::sqrt(2.0)));  // the diagonal of a unit square
  REQUIRE(net.classes[1].end == Approx(2.0 * std::sqrt(2.0)));
  REQUIRE(detail::ramp_fraction(model, 5.0) == 0.5);
  REQUIRE(detail::ramp_fraction(model, 20.0) == 1.0);
  // An isosceles trapezoid: bases 1 and 3, legs sqrt(2): diagonal^2 = 2 + 3.
  Complex q = grid(1, 1);
  q.fields(1).add("L0", FieldType::float64());
  auto r = q.field(1, "L0").values<double>();
  const auto edges = q.faces(2, 0);
  r[static_cast<std::size_t>(edges[0])] = 1.0;
  r[static_cast<std::size_t>(edges[1])] = std::sqrt(2.0);
  r[static_cast<std::size_t>(edges[2])] = 3.0;
  r[static_cast<std::size_t>(edges[3])] = std::sqrt(2.0);
  SpringModel tm;
  tm.rest_start_field = "L0";
  REQUIRE(compile_springs(q, tm).classes[1].start == Approx(std::sqrt(5.0)));
}

TEST_CASE("spring parameters are checked") {
  Complex c = sheet(1, 1);
  const double nan = std::nan("");
  for (auto bad : {-1.0, nan, std::numeric_limits<double>::infinity()}) {
    MechanicsOptions o;
    o.springs.sides.k = bad;
    CHECK_THROWS_AS(Mechanics(c, o), ValueError);
    o = MechanicsOptions{};
    o.springs.diagonals.mu = bad;
    CHECK_THROWS_AS(Mechanics(c, o), ValueError);
    o = MechanicsOptions{};
    o.springs.mass = bad;
    CHECK_THROWS_AS(Mechanics(c, o), ValueError);
    o = MechanicsOptions{};
    o.integrator.set_dt(bad);
    CHECK_THROWS_AS(Mechanics(c, o), ValueError);
  }
  MechanicsOptions zero_mass;
  zero_mass.springs.mass = 0.0;
  CHECK_THROWS_AS(Mechanics(c, zero_mass), ValueError);
  MechanicsOptions zero_dt;
  zero_dt.integrator.set_dt(0.0);
  CHECK_THROWS_AS(Mechanics(c, zero_dt), ValueError);
  c.fields(0).add("m", FieldType::float64());  // a mass field of zeros
  CHECK_THROWS_WITH(Mechanics(c, MechanicsOptions{}), Catch::Contains("vertex 0 has mass 0"));
  c.fields(0).remove("m");
  c.fields(1).add("L0", FieldType::float64());
  c.field(1, "L0").values<double>()[3] = -2.0;
  MechanicsOptions negative_rest;
  negative_rest.springs.rest_start_field = "L0";
  CHECK_THROWS_WITH(Mechanics(c, negative_rest), Catch::Contains("edge 3"));
  MechanicsOptions unknown;
  unknown.integrator.integrator = parse_integrator("verlet");
  CHECK_THROWS_AS(parse_integrator("leapfrog"), ValueError);
}

TEST_CASE("springs reload changed rest lengths as a fresh compile reads them") {
  Complex c = grid(3, 2, 1.0);
  auto L0 = c.fields(1).add("L0", FieldType::float64(), true).values<double>();
  for (double& x : L0) x = 1.0;
  SpringModel model;
  model.rest_start_field = "L0";
  SpringNetwork net = compile_springs(c, model);
  REQUIRE_THROWS_AS(reload_rest_lengths(c, model, net), ValueError);
  model.varying_rest_lengths = true;
  net = compile_springs(c, model);
  for (std::size_t e = 0; e < L0.size(); ++e) L0[e] = 1.0 + 0.1 * static_cast<double>(e);
  reload_rest_lengths(c, model, net);
  const SpringNetwork fresh = compile_springs(c, model);
  for (std::size_t k = 0; k < 2; ++k) {
    std::vector<std::array<double, 2>> reloaded, compiled;
    net.classes[k].for_each_spring(
        [&](Index, Index, double a, double b, Index) { reloaded.push_back({a, b}); });
    fresh.classes[k].for_each_spring(
        [&](Index, Index, double a, double b, Index) { compiled.push_back({a, b}); });
    REQUIRE(reloaded == compiled);
  }
  c.edit([](Editor& e) { e.split_edge(e.cell(1, 0)); });
  REQUIRE_THROWS_AS(reload_rest_lengths(c, model, net), ValueError);
}
