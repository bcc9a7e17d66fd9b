#include <cmath>

#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

namespace {

constexpr double rk4_weights[4] = {1.0, 2.0, 2.0, 1.0};
constexpr double rk4_nodes[4] = {0.0, 0.5, 0.5, 1.0};

/// Adds stage s's k = (v_s, a_s) to the weighted sums and, below the last stage,
/// forms the next stage state y + h c k in tmp_p, tmp_v.
template <class T>
void accumulate_stage(StateColumns<T>& w, int threads, int dim, int s, double h) {
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(dim);
  const T* tv[3] = {w.tmp_v.data(), w.tmp_v.data() + n, w.tmp_v.data() + 2 * n};
  const T* vs[3] = {s == 0 ? w.v[0] : tv[0], s == 0 ? w.v[1] : tv[1], s == 0 ? w.v[2] : tv[2]};
  const T weight = static_cast<T>(rk4_weights[s]);
  const T reach = static_cast<T>((s < 3 ? rk4_nodes[s + 1] : 0.0) * h);
  parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = 0; c < dims; ++c)
      for (std::size_t i = b; i < e; ++i) {
        const std::size_t k = c * n + i;
        const T kp = vs[c][i], kv = w.acc[k];
        w.sum_p[k] = (s == 0 ? T(0) : w.sum_p[k]) + weight * kp;
        w.sum_v[k] = (s == 0 ? T(0) : w.sum_v[k]) + weight * kv;
        if (s < 3) {
          w.tmp_p[k] = w.p[c][i] + reach * kp;
          w.tmp_v[k] = w.v[c][i] + reach * kv;
        }
      }
  });
}

}  // namespace

// Classic Runge-Kutta: k1 at the state itself, stages 2..4 at y + h c k.
template <class T>
void rk4_step(StepContext& step, StateColumns<T>& w) {
  const std::size_t n = w.n;
  const int threads = step.w.threads;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double h = step.options.explicit_options.dt;
  const double t = static_cast<double>(step.steps) * h;
  const std::size_t size = dims * n;
  w.tmp_p.resize(size);
  w.tmp_v.resize(size);
  w.sum_p.resize(size);
  w.sum_v.resize(size);
  const StateRefT<T> stage = w.scratch_state(step.dim);
  step.forces(w.current(step.dim), t, step.acc(w));
  for (int s = 0; s < 4; ++s) {
    accumulate_stage(w, threads, step.dim, s, h);
    if (s < 3) step.forces(stage, t + rk4_nodes[s + 1] * h, step.acc(w));
  }
  const T sixth = static_cast<T>(h / 6.0);
  step.finish(vertex_pass(n, threads,
                          [&](std::size_t i) {
                            bool ok = true;
                            for (std::size_t c = 0; c < dims; ++c) {
                              w.p[c][i] += sixth * w.sum_p[c * n + i];
                              w.v[c][i] += sixth * w.sum_v[c * n + i];
                              ok = ok & finite(w.p[c][i]) & finite(w.v[c][i]);
                            }
                            return ok;
                          }),
              w);
  step.last_dt = h;
  step.time = static_cast<double>(step.steps + 1) * h;
}

template void rk4_step<double>(StepContext&, StateColumns<double>&);
template void rk4_step<float>(StepContext&, StateColumns<float>&);

}  // namespace topocoll::detail
