#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

// The paper's listing: a_new = F(p, v)/m, then v += dt a_old, p += dt v_old, a = a_new.
void paper_euler_step(StepContext& step) {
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
      w.v[c][i] = v_old + dt * w.a[c][i];
      w.p[c][i] += dt * v_old;
      w.a[c][i] = w.acc[c * n + i];
      ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
    }
    return ok;
  }));
  step.last_dt = dt;
  step.time = static_cast<double>(step.steps + 1) * dt;
}

}  // namespace topocoll::detail
