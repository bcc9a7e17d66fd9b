#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

// Velocity Verlet: half kick, drift, force, half kick. The force of the end of a
// step is the start of the next (kept in ax, ay, az). Damping makes the force
// depend on the velocity: it is evaluated at the predicted end velocity v + dt a
// (the half-kicked one would cost an order of accuracy). Without damping or drag
// this is exactly velocity Verlet.
template <class T>
void verlet_step(StepContext& step, StateColumns<T>& w) {
  const std::size_t n = w.n;
  const int threads = step.w.threads;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double dt = step.options.explicit_options.dt;
  const double t = static_cast<double>(step.steps) * dt;
  const T h = static_cast<T>(dt), half = static_cast<T>(0.5 * dt);
  if (!step.w.verlet_primed) {
    VectorRefT<T> a_ref;
    for (std::size_t c = 0; c < dims; ++c) a_ref.x[c] = w.a[c];
    step.forces(w.current(step.dim), t, a_ref);
    step.w.verlet_primed = true;
  }
  w.tmp_v.resize(dims * n);
  step.finish(vertex_pass(n, threads,
                          [&](std::size_t i) {
                            bool ok = true;
                            for (std::size_t c = 0; c < dims; ++c) {
                              const T v_half = w.v[c][i] + half * w.a[c][i];
                              w.tmp_v[c * n + i] = v_half + half * w.a[c][i];  // predicted end velocity
                              w.v[c][i] = v_half;
                              w.p[c][i] += h * v_half;
                              ok = ok & finite(w.p[c][i]) & finite(v_half);
                            }
                            return ok;
                          }),
              w);
  const T* pp[3] = {w.p[0], w.p[1], w.p[2]};
  const T* vv[3] = {w.tmp_v.data(), w.tmp_v.data() + n, w.tmp_v.data() + 2 * n};
  step.forces(w.state(pp, vv, step.dim), t + dt, step.acc(w));
  step.finish(vertex_pass(n, threads,
                          [&](std::size_t i) {
                            bool ok = true;
                            for (std::size_t c = 0; c < dims; ++c) {
                              w.v[c][i] += half * w.acc[c * n + i];
                              w.a[c][i] = w.acc[c * n + i];
                              ok = ok & finite(w.v[c][i]);
                            }
                            return ok;
                          }),
              w);
  step.last_dt = dt;
  step.time = static_cast<double>(step.steps + 1) * dt;
}

template void verlet_step<double>(StepContext&, StateColumns<double>&);
template void verlet_step<float>(StepContext&, StateColumns<float>&);

}  // namespace topocoll::detail
