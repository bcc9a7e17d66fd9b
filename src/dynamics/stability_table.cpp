// The stability table, computed: each explicit scheme's one-step map on the damped
// linear mode x'' = -w^2 x - 2 z w x' is a small matrix A(h); h is stable while the
// powers of A(h) stay bounded. Bisection finds the largest such h.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "topocoll/dynamics/integrators.hpp"

namespace topocoll {

namespace {

// The state (x, v, a): a is the acceleration some schemes carry between steps.
using State = std::array<double, 3>;
using Matrix = std::array<std::array<double, 3>, 3>;

struct Mode {
  double w2, c;  // x'' = -w2 x - c x'
  double force(double x, double v) const { return -w2 * x - c * v; }
};

State step(Integrator integrator, const Mode& m, double h, State s) {
  auto [x, v, a] = s;
  switch (integrator) {
    case Integrator::paper_euler: {  // the paper's listing: the acceleration lags a step
      const double a_new = m.force(x, v);
      return {x + h * v, v + h * a, a_new};
    }
    case Integrator::euler:
      return {x + h * v, v + h * m.force(x, v), 0};
    case Integrator::symplectic_euler: {
      const double v1 = v + h * m.force(x, v);
      return {x + h * v1, v1, 0};
    }
    case Integrator::verlet: {  // the end force at the predicted velocity, as the kernel
      const double v_half = v + 0.5 * h * a, x1 = x + h * v_half;
      const double a1 = m.force(x1, v_half + 0.5 * h * a);
      return {x1, v_half + 0.5 * h * a1, a1};
    }
    case Integrator::rk4: {
      const double k1x = v, k1v = m.force(x, v);
      const double k2x = v + 0.5 * h * k1v, k2v = m.force(x + 0.5 * h * k1x, k2x);
      const double k3x = v + 0.5 * h * k2v, k3v = m.force(x + 0.5 * h * k2x, k3x);
      const double k4x = v + h * k3v, k4v = m.force(x + h * k3x, k4x);
      return {x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x), v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v), 0};
    }
    case Integrator::implicit_euler:
    case Integrator::dopri5:
      break;
  }
  return s;
}

Matrix one_step_map(Integrator integrator, const Mode& m, double h) {
  Matrix A{};
  for (std::size_t j = 0; j < 3; ++j) {
    State e{};
    e[j] = 1;
    // verlet carries a = F(x, v); a state whose a disagrees never occurs, so column 2
    // follows from the others (a = -w2 x - c v) and is left at zero.
    if (integrator == Integrator::verlet && j == 2) continue;
    if (integrator == Integrator::verlet) e[2] = m.force(e[0], e[1]);
    const State out = step(integrator, m, h, e);
    for (std::size_t i = 0; i < 3; ++i) A[i][j] = out[i];
  }
  return A;
}

Matrix square(const Matrix& A) {
  Matrix B{};
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      for (std::size_t k = 0; k < 3; ++k) B[i][j] += A[i][k] * A[k][j];
  return B;
}

/// Whether A^(2^50) stays bounded: a spectral radius above 1 + 1e-13 makes it explode.
bool bounded_powers(Matrix A) {
  for (int k = 0; k < 50; ++k) {
    A = square(A);
    double largest = 0;
    for (const auto& row : A)
      for (double x : row) largest = std::max(largest, std::abs(x));
    if (!(largest < 1e12)) return false;
    if (largest < 1e-12) return true;
  }
  return true;
}

}  // namespace

double stable_dt(Integrator integrator, StiffestMode mode) {
  if (!(mode.omega > 0) || integrator == Integrator::implicit_euler || integrator == Integrator::dopri5)
    return std::numeric_limits<double>::infinity();
  const Mode m{mode.omega * mode.omega, 2 * mode.zeta * mode.omega};
  const auto stable = [&](double h) { return bounded_powers(one_step_map(integrator, m, h)); };
  // In units of 1/omega every limit is below 4; one below 1e-4 (forward Euler with
  // almost no damping) is reported as none.
  double lo = 1e-4 / mode.omega, hi = 4 / mode.omega;
  if (!stable(lo)) return 0;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (stable(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace topocoll
