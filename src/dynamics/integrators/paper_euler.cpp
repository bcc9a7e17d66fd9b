#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

// The paper's listing: a_new = F(p, v)/m, then v += dt a_old, p += dt v_old, a = a_new.
template <class T>
void paper_euler_step(StepContext& step, StateColumns<T>& w) {
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double dt = step.options.explicit_options.dt;
  const T h = static_cast<T>(dt);
  step.forces(w.current(step.dim), static_cast<double>(step.steps) * dt, step.acc(w));
  step.finish(vertex_pass(n, step.w.threads,
                          [&](std::size_t i) {
                            bool ok = true;
                            for (std::size_t c = 0; c < dims; ++c) {
                              const T v_old = w.v[c][i];
                              w.v[c][i] = v_old + h * w.a[c][i];
                              w.p[c][i] += h * v_old;
                              w.a[c][i] = w.acc[c * n + i];
                              ok = ok & finite(w.p[c][i]) & finite(w.v[c][i]);
                            }
                            return ok;
                          }),
              w);
  step.last_dt = dt;
  step.time = static_cast<double>(step.steps + 1) * dt;
}

template void paper_euler_step<double>(StepContext&, StateColumns<double>&);
template void paper_euler_step<float>(StepContext&, StateColumns<float>&);

}  // namespace topocoll::detail
