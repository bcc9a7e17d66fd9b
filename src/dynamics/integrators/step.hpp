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

/// The state an explicit integrator advances (`dim` columns of positions,
/// velocities and, for paper_euler and verlet, accelerations) and its scratch, SoA
/// (component c of vertex i at c n + i), in precision T.
template <class T>
struct StateColumns {
  std::size_t n = 0;
  std::array<T*, 3> p{}, v{}, a{};
  std::vector<T> acc, tmp_p, tmp_v, sum_p, sum_v;

  StateRefT<T> state(const T* const* pp, const T* const* vv, int dim) const {
    StateRefT<T> s;
    s.dim = dim;
    s.n = n;
    for (int c = 0; c < dim; ++c) {
      s.p[static_cast<std::size_t>(c)] = pp[c];
      s.v[static_cast<std::size_t>(c)] = vv[c];
    }
    return s;
  }
  StateRefT<T> current(int dim) const {
    const T* pp[3] = {p[0], p[1], p[2]};
    const T* vv[3] = {v[0], v[1], v[2]};
    return state(pp, vv, dim);
  }
  /// The stage state held in tmp_p, tmp_v.
  StateRefT<T> scratch_state(int dim) const {
    const T* tp[3] = {tmp_p.data(), tmp_p.data() + n, tmp_p.data() + 2 * n};
    const T* tv[3] = {tmp_v.data(), tmp_v.data() + n, tmp_v.data() + 2 * n};
    return state(tp, tv, dim);
  }
  static VectorRefT<T> soa(std::vector<T>& buffer, std::size_t n, int dim) {
    VectorRefT<T> r;
    for (int c = 0; c < dim; ++c)
      r.x[static_cast<std::size_t>(c)] = buffer.data() + static_cast<std::size_t>(c) * n;
    return r;
  }
};

/// A float32 run's state: columns of its own. The vertex fields stay float64, the
/// collection's values; Mechanics copies the state from them when a call starts and
/// back before a callback and when it returns.
struct SingleState : StateColumns<float> {
  std::vector<float> storage;  // p, v, a: 3 columns each
  bool loaded = false;
  bool dirty = false;  // a step changed it since it was copied to the fields
  std::uint64_t topology_version = 0;
};

/// The float64 columns are the vertex fields themselves (p, v, a point into them).
struct MechanicsWorkspace : StateColumns<double> {
  SpringNetwork net;
  bool compiled = false;
  SpringUpdate last_update;
  int threads = 1;
  MassRef mass;
  std::vector<double> dv;
  ImplicitGeometry implicit_geometry;         // implicit_euler's spring blocks, reused across steps
  std::array<std::vector<double>, 7> kp, kv;  // dopri5 stages
  bool verlet_primed = false;
  bool fsal = false;
  double next_dt = 0;
  SingleState single;
};

/// The NumericalError of a non-finite value at `vertex`, naming its field, then `hint`.
[[noreturn]] void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRef& s,
                             const char* what, const std::string& hint);
[[noreturn]] void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRefT<float>& s,
                             const char* what, const std::string& hint);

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
  template <class T>
  void forces(const StateRefT<T>& s, double t, VectorRefT<T> out) const {
    const std::int64_t bad = accelerations(w.net, model, s, t, w.mass, out, w.threads);
    if (bad >= 0) non_finite(steps, time, bad, s, "the spring force", stability_hint());
  }
  /// Reports the first vertex at or after `from` that a pass over `state` left
  /// non-finite (if from >= 0, see vertex_pass) as a NumericalError.
  template <class T>
  void finish(std::int64_t from, const StateColumns<T>& state) const {
    if (from < 0) return;
    const StateRefT<T> s = state.current(dim);
    const auto finite_at = [&](std::size_t i) {
      for (std::size_t c = 0; c < static_cast<std::size_t>(dim); ++c)
        if (!finite(s.p[c][i]) || !finite(s.v[c][i])) return false;
      return true;
    };
    auto vertex = static_cast<std::size_t>(from);
    while (vertex + 1 < s.n && finite_at(vertex)) ++vertex;
    // last_dt is still the previous step's: for fixed steps, time + last_dt is where this one ends.
    non_finite(steps + 1, time + last_dt, static_cast<std::int64_t>(vertex), s, "the state",
               stability_hint());
  }
  void finish(std::int64_t bad) const { finish(bad, static_cast<const StateColumns<double>&>(w)); }
  /// The stability table's dt for this integrator at the network's stiffness, beside
  /// the dt in use: what an error on a non-finite value suggests.
  std::string stability_hint() const;
  /// The acceleration scratch of `state`.
  template <class T>
  VectorRefT<T> acc(StateColumns<T>& state) const {
    return StateColumns<T>::soa(state.acc, state.n, dim);
  }
  VectorRef acc() const { return acc<double>(w); }
};

/// A pass over the vertices that writes new values: body(i) updates vertex i and
/// returns whether its new values are finite, without branching (`ok & finite(x)`),
/// so that the check costs a compare per value. Returns the start of the first block
/// holding a non-finite value (finish() finds the vertex there), or -1.
template <class Body>
std::int64_t vertex_pass(std::size_t n, int threads, Body&& body) {
  const std::size_t blocks = (n + parallel_block - 1) / parallel_block;
  std::vector<std::int64_t> bad(std::max<std::size_t>(blocks, 1), -1);
  parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; s += parallel_block) {
      bool all_finite = true;
      const std::size_t stop = std::min(e, s + parallel_block);
      for (std::size_t i = s; i < stop; ++i) all_finite = all_finite & body(i);
      bad[s / parallel_block] = all_finite ? -1 : static_cast<std::int64_t>(s);
    }
  });
  for (std::int64_t x : bad)
    if (x >= 0) return x;
  return -1;
}

// The explicit schemes, in either precision (instantiated for double and float).
template <class T>
void paper_euler_step(StepContext& step, StateColumns<T>& state);
template <class T>
void euler_step(StepContext& step, StateColumns<T>& state);
template <class T>
void symplectic_euler_step(StepContext& step, StateColumns<T>& state);
template <class T>
void verlet_step(StepContext& step, StateColumns<T>& state);
template <class T>
void rk4_step(StepContext& step, StateColumns<T>& state);
void implicit_euler_step(StepContext& step);
void dopri5_step(StepContext& step);

}  // namespace topocoll::detail
