#pragma once
// Small mechanical systems for the dynamics tests.
#include <cmath>
#include <random>

#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"

namespace topocoll::testing {

/// One cube (8 vertices, 12 sides, 12 diagonals) at rest at its current shape,
/// then disturbed by a deterministic random displacement of size `shake`.
inline Complex shaken_cube(double shake, unsigned seed = 7) {
  Complex c = sheet(1, 1);
  set_rest_lengths_to_current(c, "L0");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-shake, shake);
  for (const char* name : {"px", "py", "pz"})
    for (double& x : c.field(0, name).values<double>()) x += u(rng);
  return c;
}

inline MechanicsOptions resting_springs(Integrator integrator, double dt, double k = 10, double mu = 0) {
  MechanicsOptions o;
  o.springs.sides = {k, mu};
  o.springs.diagonals = {k, mu};
  o.springs.rest_start_field = "L0";  // the diagonals rest at their trapezoid length: the cube's
  o.integrator.integrator = integrator;
  o.integrator.set_dt(dt);
  o.threads = 1;
  return o;
}

inline std::vector<double> positions(const Complex& c) {
  std::vector<double> out;
  for (const char* name : {"px", "py", "pz"}) {
    auto p = c.field(0, name).values<double>();
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

inline double max_distance(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size() / 3;
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::hypot(a[i] - b[i], a[n + i] - b[n + i], a[2 * n + i] - b[2 * n + i]));
  return worst;
}

}  // namespace topocoll::testing
