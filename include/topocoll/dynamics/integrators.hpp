#pragma once
// Time integrators of the mass-spring mechanics, selected by name. Each has an
// options struct with documented defaults, checked before a run starts.
//
//   name               order  stability (undamped spring of stiffness k, mass m; w = sqrt(k/m))
//   paper_euler        1      unstable for every dt without damping (the paper's listing:
//                             a lagged forward Euler); needs mu dt/m large enough
//   euler              1      unstable without damping (forward Euler); with damping, dt < 2 mu/k
//   symplectic_euler   1      w dt < 2 (semi-implicit Euler), bounded energy error
//   verlet             2      w dt < 2 (velocity Verlet), bounded energy error
//   rk4                4      w dt < 2.83 (classic Runge-Kutta)
//   implicit_euler     1      unconditionally stable (backward Euler linearised as in
//                             Baraff & Witkin 1998, one conjugate-gradient solve per step)
//   dopri5             5(4)   adaptive Dormand-Prince with error control (rtol, atol)
#include <string>
#include <string_view>
#include <vector>

namespace topocoll {

enum class Integrator { paper_euler, euler, symplectic_euler, verlet, rk4, implicit_euler, dopri5 };

std::string_view name(Integrator integrator);
/// Parses one of the names above; ValueError listing them otherwise.
Integrator parse_integrator(std::string_view name);
/// Every integrator, in the order of the table above.
const std::vector<Integrator>& all_integrators();
/// The nominal order of accuracy.
int order(Integrator integrator);

/// The stiffest mode of a spring network, from a bound (Gershgorin's) on the
/// eigenvalues of M^-1 K: omega^2 <= max over vertices of 2 sum(k) / m. An upper bound,
/// so stable_dt from it is on the safe side.
struct StiffestMode {
  double omega = 0;  ///< angular frequency bound, rad per time unit
  double zeta = 0;   ///< its damping ratio, (2 sum(mu) + drag) / (2 m omega) at that vertex
};

/// The stability table: the largest dt at which `integrator` keeps the damped mode
/// x'' = -omega^2 x - 2 zeta omega x' bounded, from the spectral radius of the
/// scheme's one-step map on it. Undamped: symplectic_euler, verlet 2 / omega; rk4
/// 2 sqrt(2) / omega; euler, paper_euler 0 (they need damping: 2 zeta / omega when
/// zeta is small; a limit below 1e-4 / omega is reported as 0). Heavy damping lowers every explicit limit
/// (symplectic_euler: 2 / (omega (zeta + sqrt(zeta^2 + 1)))). implicit_euler, dopri5: infinity.
double stable_dt(Integrator integrator, StiffestMode mode);

/// paper_euler, euler, symplectic_euler, verlet, rk4.
struct ExplicitOptions {
  double dt = 0.01;  ///< time step (> 0, finite)
};

struct ImplicitEulerOptions {
  double dt = 0.01;             ///< time step (> 0, finite)
  double cg_tolerance = 1e-10;  ///< relative residual of the conjugate-gradient solve
  int cg_max_iterations = 500;  ///< per step; not converging is a NumericalError
  /// Baraff & Witkin's definiteness fix: a compressed spring's transverse stiffness
  /// k (1 - L0/L) is negative and can make the system indefinite; it is clamped to 0.
  bool clamp_compression = true;
};

struct AdaptiveOptions {
  double dt = 0.01;      ///< first step tried (> 0)
  double dt_min = 1e-9;  ///< a step that would have to be smaller is a NumericalError
  double dt_max = 1.0;   ///< largest step taken
  double rtol = 1e-6;    ///< relative tolerance on positions and velocities
  double atol = 1e-9;    ///< absolute tolerance
  double safety = 0.9;   ///< step-size safety factor
  /// Take fixed steps of size dt without error control (to measure the order).
  bool fixed_step = false;
};

/// The options of every integrator; `integrator` picks which ones apply.
struct IntegratorOptions {
  Integrator integrator = Integrator::paper_euler;
  ExplicitOptions explicit_options;
  ImplicitEulerOptions implicit_euler;
  AdaptiveOptions adaptive;

  /// The (first) time step of the selected integrator.
  double dt() const;
  /// Sets the time step of every integrator.
  void set_dt(double dt);
  /// Throws ValueError naming the option at fault.
  void validate() const;
};

}  // namespace topocoll
