#pragma once
// What the integrators share: the Mechanics' workspace (its state columns and
// scratch), the clock they advance, and the checks that stop a run on a non-finite
// value. One function per integrator takes one step; Mechanics::step picks it.
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "core/parallel.hpp"
#include "dynamics/forces.hpp"
#include "topocoll/dynamics/integrators.hpp"
#include "topocoll/dynamics/springs.hpp"

namespace topocoll::detail {

inline constexpr const char* position_names[3] = {"px", "py", "pz"};
inline constexpr const char* velocity_names[3] = {"vx", "vy", "vz"};
inline constexpr const char* acceleration_names[3] = {"ax", "ay", "az"};

struct MechanicsWorkspace {
  SpringNetwork net;
  bool compiled = false;
  SpringUpdate last_update;
  int threads = 1;
  std::size_t n = 0;
  std::array<double*, 3> p{}, v{}, a{};
  MassRef mass;
  // Scratch, SoA (component c of vertex i at c n + i).
  std::vector<double> acc, tmp_p, tmp_v, sum_p, sum_v, dv;
  std::array<std::vector<double>, 7> kp, kv;  // dopri5 stages
  bool verlet_primed = false;
  bool fsal = false;
  double next_dt = 0;

  StateRef state(const double* const* pp, const double* const* vv, int dim) const {
    StateRef s;
    s.dim = dim;
    s.n = n;
    for (int c = 0; c < dim; ++c) {
      s.p[static_cast<std::size_t>(c)] = pp[c];
      s.v[static_cast<std::size_t>(c)] = vv[c];
    }
    return s;
  }
  StateRef current(int dim) const {
    const double* pp[3] = {p[0], p[1], p[2]};
    const double* vv[3] = {v[0], v[1], v[2]};
    return state(pp, vv, dim);
  }
  /// The stage state held in tmp_p, tmp_v.
  StateRef scratch_state(int dim) const {
    const double* tp[3] = {tmp_p.data(), tmp_p.data() + n, tmp_p.data() + 2 * n};
    const double* tv[3] = {tmp_v.data(), tmp_v.data() + n, tmp_v.data() + 2 * n};
    return state(tp, tv, dim);
  }
  static VectorRef soa(std::vector<double>& buffer, std::size_t n, int dim) {
    VectorRef r;
    for (int c = 0; c < dim; ++c)
      r.x[static_cast<std::size_t>(c)] = buffer.data() + static_cast<std::size_t>(c) * n;
    return r;
  }
};

/// One step of the Mechanics as an integrator sees it: the workspace, the options,
/// and the Mechanics' clock and counters, which the step advances (all but `steps`,
/// which Mechanics::step counts after the integrator returns).
struct StepContext {
  MechanicsWorkspace& w;
  const SpringModel& model;
  const IntegratorOptions& options;
  int dim;
  std::int64_t steps;
  double& time;
  double& last_dt;
  std::int64_t& rejected;
  std::int64_t& solver_iterations;
  double horizon;  ///< dopri5 does not step past it

  /// out = a(s, t); a non-finite acceleration stops the run (NumericalError).
  void forces(const StateRef& s, double t, VectorRef out) const;
  /// Reports the first vertex a pass left non-finite (if bad >= 0) as a NumericalError.
  void finish(std::int64_t bad) const;
  /// The acceleration scratch w.acc.
  VectorRef acc() const { return MechanicsWorkspace::soa(w.acc, w.n, dim); }
};

/// The NumericalError of a non-finite value at `vertex`, naming its field.
[[noreturn]] void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRef& s,
                             const char* what);

/// A pass over the vertices that writes new values and reports the first vertex
/// whose values are not finite (-1 if none).
template <class Body>
std::int64_t vertex_pass(std::size_t n, int threads, Body&& body) {
  const std::size_t blocks = (n + parallel_block - 1) / parallel_block;
  std::vector<std::int64_t> bad(std::max<std::size_t>(blocks, 1), -1);
  parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; s += parallel_block) {
      std::int64_t first = -1;
      const std::size_t stop = std::min(e, s + parallel_block);
      for (std::size_t i = s; i < stop; ++i)
        if (!body(i) && first < 0) first = static_cast<std::int64_t>(i);
      bad[s / parallel_block] = first;
    }
  });
  for (std::int64_t x : bad)
    if (x >= 0) return x;
  return -1;
}

void paper_euler_step(StepContext& step);
void euler_step(StepContext& step);
void symplectic_euler_step(StepContext& step);
void verlet_step(StepContext& step);
void rk4_step(StepContext& step);
void implicit_euler_step(StepContext& step);
void dopri5_step(StepContext& step);

}  // namespace topocoll::detail
