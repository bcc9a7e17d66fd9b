#include "topocoll/dynamics/integrators.hpp"

#include <cmath>
#include <limits>

#include "core/check.hpp"

namespace topocoll {

std::string_view name(Integrator integrator) {
  switch (integrator) {
    case Integrator::paper_euler:
      return "paper_euler";
    case Integrator::euler:
      return "euler";
    case Integrator::symplectic_euler:
      return "symplectic_euler";
    case Integrator::verlet:
      return "verlet";
    case Integrator::rk4:
      return "rk4";
    case Integrator::implicit_euler:
      return "implicit_euler";
    case Integrator::dopri5:
      return "dopri5";
  }
  return "?";
}

const std::vector<Integrator>& all_integrators() {
  static const std::vector<Integrator> all{
      Integrator::paper_euler, Integrator::euler, Integrator::symplectic_euler,
      Integrator::verlet,      Integrator::rk4,   Integrator::implicit_euler,
      Integrator::dopri5};
  return all;
}

Integrator parse_integrator(std::string_view text) {
  for (Integrator i : all_integrators())
    if (name(i) == text) return i;
  TC_FAIL(ValueError, "unknown integrator '"
                          << text
                          << "' (paper_euler, euler, symplectic_euler, verlet, rk4, implicit_euler, "
                             "dopri5)");
}

int order(Integrator integrator) {
  switch (integrator) {
    case Integrator::verlet:
      return 2;
    case Integrator::rk4:
      return 4;
    case Integrator::dopri5:
      return 5;
    default:
      return 1;
  }
}

double IntegratorOptions::dt() const {
  switch (integrator) {
    case Integrator::implicit_euler:
      return implicit_euler.dt;
    case Integrator::dopri5:
      return adaptive.dt;
    default:
      return explicit_options.dt;
  }
}

void IntegratorOptions::set_dt(double dt) {
  explicit_options.dt = dt;
  implicit_euler.dt = dt;
  adaptive.dt = dt;
}

namespace {
void positive(double value, const char* what) {
  TC_REQUIRE(std::isfinite(value) && value > 0, ValueError,
             "integrator options: " << what << " = " << value << " must be finite and > 0");
}
}  // namespace

void IntegratorOptions::validate() const {
  switch (integrator) {
    case Integrator::implicit_euler:
      positive(implicit_euler.dt, "dt");
      positive(implicit_euler.cg_tolerance, "cg_tolerance");
      TC_REQUIRE(
          implicit_euler.cg_max_iterations >= 1, ValueError,
          "integrator options: cg_max_iterations = " << implicit_euler.cg_max_iterations << " must be >= 1");
      break;
    case Integrator::dopri5:
      positive(adaptive.dt, "dt");
      positive(adaptive.dt_min, "dt_min");
      positive(adaptive.dt_max, "dt_max");
      positive(adaptive.rtol, "rtol");
      TC_REQUIRE(std::isfinite(adaptive.atol) && adaptive.atol >= 0, ValueError,
                 "integrator options: atol = " << adaptive.atol << " must be finite and >= 0");
      TC_REQUIRE(
          adaptive.dt_min <= adaptive.dt_max, ValueError,
          "integrator options: dt_min = " << adaptive.dt_min << " exceeds dt_max = " << adaptive.dt_max);
      TC_REQUIRE(adaptive.safety > 0 && adaptive.safety <= 1, ValueError,
                 "integrator options: safety = " << adaptive.safety << " must be in (0, 1]");
      break;
    default:
      positive(explicit_options.dt, "dt");
  }
}

}  // namespace topocoll
