#pragma once
// Mass-spring mechanics on a complex: the positions (px, py[, pz]) and velocities
// (vx, vy[, vz]) are the vertex fields themselves, so numpy views and saved files see
// the state as it runs. The springs are compiled once (SpringNetwork); after a
// topology change the next step rebuilds the springs of the changed cells only
// (update_springs), with the same results as a fresh compile, bit for bit.
//
// Fields a run needs and the complex lacks are added: the velocities (zero), and
// for paper_euler and verlet the accelerations ax, ay[, az] they carry between steps
// (zero at first, as the paper's init_0 sets them). Faces and volumes get nothing.
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string_view>

#include "topocoll/complex/complex.hpp"
#include "topocoll/dynamics/integrators.hpp"
#include "topocoll/dynamics/springs.hpp"

namespace topocoll {

namespace detail {
struct MechanicsWorkspace;
}

/// The precision of the mechanics state (positions, velocities, accelerations, the
/// spring forces). float32 halves the state's memory traffic; it is for the explicit
/// integrators (paper_euler, euler, symplectic_euler, verlet, rk4). Its state lives
/// in columns of the Mechanics: the vertex fields stay float64, copied from when a
/// call of step() or run() starts and back before each callback and when it returns.
enum class Precision { float64, float32 };
std::string_view name(Precision precision);
/// "float64" or "float32"; ValueError otherwise.
Precision parse_precision(std::string_view name);

struct MechanicsOptions {
  SpringModel springs;
  IntegratorOptions integrator;
  int threads = 0;  ///< 0: every core; results do not depend on it
  Precision precision = Precision::float64;
  void validate() const;
};

struct Diagnostics {
  std::int64_t step = 0;
  double time = 0;
  double kinetic = 0;                        ///< sum m |v|^2 / 2
  double potential = 0;                      ///< sum over springs k (L - L0)^2 / 2
  std::array<double, 3> momentum{};          ///< sum m v
  std::array<double, 3> angular_momentum{};  ///< sum m p x v (about the origin)
  double energy() const { return kinetic + potential; }
};

class Mechanics {
 public:
  /// Validates the options and the complex (positions present, masses > 0) and
  /// compiles the springs. The complex must outlive the Mechanics.
  Mechanics(Complex& complex, MechanicsOptions options);
  ~Mechanics();
  Mechanics(const Mechanics&) = delete;
  Mechanics& operator=(const Mechanics&) = delete;

  /// One step (for dopri5: one accepted step). On a non-finite value, throws
  /// NumericalError naming the step, the vertex and the field, and leaves the state
  /// of the last finite step wherever the integrator can (see docs/dynamics.md).
  void step();

  /// What a run does between steps.
  struct Run {
    std::int64_t max_steps = std::numeric_limits<std::int64_t>::max();
    double until_time = std::numeric_limits<double>::infinity();  ///< stop once time() >= this
    std::function<bool(const Mechanics&)> stop;                   ///< checked after every step
    std::function<void(const Mechanics&)>
        progress;  ///< every `every` steps and at the end; may throw to abort
    std::int64_t every = 100;
  };
  /// Steps until one of the run's conditions holds; returns the steps taken.
  std::int64_t run(const Run& run);

  std::int64_t steps() const { return steps_; }
  double time() const { return time_; }
  /// The size of the last step taken (dopri5: adaptive), or of the next for fixed steps.
  double last_dt() const { return last_dt_; }
  /// The number of rejected steps (dopri5) and CG iterations (implicit_euler) so far.
  std::int64_t rejected_steps() const { return rejected_; }
  std::int64_t solver_iterations() const { return solver_iterations_; }

  Diagnostics diagnostics() const;
  /// The bound on the springs' stiffest mode; stable_dt(options().integrator.integrator,
  /// stiffest_mode()) is the stability table's largest dt. Cost: O(springs).
  StiffestMode stiffest_mode() const;
  /// The spring rest length scale at time t: min(1, t / ramp_time).
  double ramp(double t) const;

  /// The scene changed the rest-length fields (growth): the springs take the new
  /// rest lengths before the next step. Needs options.springs.varying_rest_lengths.
  /// Cost: O(springs), after following a topology change since the last step.
  void reload_rest_lengths();

  const MechanicsOptions& options() const { return options_; }
  Complex& complex() { return complex_; }
  const Complex& complex() const { return complex_; }
  const SpringNetwork& network() const;
  /// What the last topology change did to the springs (update_springs): the
  /// vertices and blocks rebuilt, or a recompile.
  const SpringUpdate& last_spring_update() const;
  int dimension() const { return dim_; }

 private:
  /// Brings the springs to the complex's topology (compiled once, then updated).
  void follow_topology();
  void refresh();
  /// One step, without copying a float32 state back to the fields.
  void advance();
  /// float32 runs: the state from the fields, and back (when a step changed it).
  void load_single();
  void store_single();

  Complex& complex_;
  MechanicsOptions options_;
  int dim_ = 3;
  std::int64_t steps_ = 0;
  double time_ = 0;
  double last_dt_ = 0;
  std::int64_t rejected_ = 0;
  std::int64_t solver_iterations_ = 0;
  double horizon_ = std::numeric_limits<double>::infinity();  // dopri5 does not step past it
  std::unique_ptr<detail::MechanicsWorkspace> work_;
};

}  // namespace topocoll
