#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

// Forward Euler: v += dt a(p, v), p += dt v_old.
void euler_step(StepContext& step) {
  MechanicsWorkspace& w = step.w;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double dt = step.options.explicit_options.dt;
  const double t = static_cast<double>(step.steps) * dt;
  step.forces(w.current(step.dim), t, step.acc());
  step.finish(vertex_pass(n, w.threads, [&](std::size_t i) {
    bool ok = true;
    for (std::size_t c = 0; c < dims; ++c) {
      const double v_old = w.v[c][i];
      w.v[c][i] = v_old + dt * w.acc[c * n + i];
      w.p[c][i] += dt * v_old;
      ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
    }
    return ok;
  }));
  step.last_dt = dt;
  step.time = static_cast<double>(step.steps + 1) * dt;
}

}  // namespace topocoll::detail
