#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

// Semi-implicit Euler: v += dt a(p, v), then p += dt v with the new velocity.
template <class T>
void symplectic_euler_step(StepContext& step, StateColumns<T>& w) {
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double dt = step.options.explicit_options.dt;
  const T h = static_cast<T>(dt);
  step.forces(w.current(step.dim), static_cast<double>(step.steps) * dt, step.acc(w));
  step.finish(vertex_pass(n, step.w.threads,
                          [&](std::size_t i) {
                            bool ok = true;
                            for (std::size_t c = 0; c < dims; ++c) {
                              w.v[c][i] = w.v[c][i] + h * w.acc[c * n + i];
                              w.p[c][i] += h * w.v[c][i];
                              ok = ok & finite(w.p[c][i]) & finite(w.v[c][i]);
                            }
                            return ok;
                          }),
              w);
  step.last_dt = dt;
  step.time = static_cast<double>(step.steps + 1) * dt;
}

template void symplectic_euler_step<double>(StepContext&, StateColumns<double>&);
template void symplectic_euler_step<float>(StepContext&, StateColumns<float>&);

}  // namespace topocoll::detail
