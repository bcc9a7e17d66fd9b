#include <cmath>

#include "core/check.hpp"
#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {

namespace {
// Dormand-Prince 5(4): the nodes, the stages and the error weights (b - b*).
constexpr double dp_c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
constexpr double dp_a[7][6] = {
    {},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
constexpr double dp_e[7] = {71.0 / 57600,      0.0,        -71.0 / 16695, 71.0 / 1920,
                            -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

void resize_stages(MechanicsWorkspace& w, std::size_t size) {
  for (auto& k : w.kp) k.resize(size);
  for (auto& k : w.kv) k.resize(size);
  w.tmp_p.resize(size);
  w.tmp_v.resize(size);
}

/// The first stage k0 = (v, a) at the state; after an accepted step it is the last
/// stage of that step (first same as last) and is not evaluated again.
void first_stage(StepContext& step) {
  MechanicsWorkspace& w = step.w;
  if (w.fsal) return;
  step.forces(w.current(step.dim), step.time, MechanicsWorkspace::soa(w.kv[0], w.n, step.dim));
  for (std::size_t c = 0; c < static_cast<std::size_t>(step.dim); ++c)
    std::copy(w.v[c], w.v[c] + w.n, w.kp[0].data() + c * w.n);
  w.fsal = true;
}

/// The step size to try first. It does not cross the end of the ramp (a kink in
/// the rest lengths) or the time a run asked to stop at.
double first_try(const StepContext& step) {
  const AdaptiveOptions& ao = step.options.adaptive;
  double h = ao.fixed_step ? ao.dt : std::min(step.w.next_dt, ao.dt_max);
  const double ramp_end = step.model.ramp_time;
  if (!ao.fixed_step && ramp_end > step.time && step.time + h > ramp_end) h = ramp_end - step.time;
  if (!ao.fixed_step && step.horizon > step.time && step.time + h > step.horizon)
    h = step.horizon - step.time;
  return h;
}

/// Stages 1..6 of a step of size h; the 7th stage state, left in tmp_p, tmp_v, is
/// the 5th-order solution.
void stages(StepContext& step, const StateRef& stage, double h) {
  MechanicsWorkspace& w = step.w;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  for (int s = 1; s < 7; ++s) {
    parallel_blocks(n, w.threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t c = 0; c < dims; ++c)
        for (std::size_t i = b; i < e; ++i) {
          const std::size_t k = c * n + i;
          double sp = 0, sv = 0;
          for (int j = 0; j < s; ++j) {
            sp += dp_a[s][j] * w.kp[static_cast<std::size_t>(j)][k];
            sv += dp_a[s][j] * w.kv[static_cast<std::size_t>(j)][k];
          }
          w.tmp_p[k] = w.p[c][i] + h * sp;
          w.tmp_v[k] = w.v[c][i] + h * sv;
          w.kp[static_cast<std::size_t>(s)][k] = w.tmp_v[k];
        }
    });
    step.forces(stage, step.time + dp_c[s] * h,
                MechanicsWorkspace::soa(w.kv[static_cast<std::size_t>(s)], n, step.dim));
  }
}

/// The RMS of the error h sum e_j k_j, each component scaled by atol + rtol |y|.
double error_norm(const StepContext& step, double h) {
  const MechanicsWorkspace& w = step.w;
  const AdaptiveOptions& ao = step.options.adaptive;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  const double err2 = parallel_sum(n, w.threads, 0.0, [&](std::size_t b, std::size_t e) {
    double sum = 0;
    for (std::size_t c = 0; c < dims; ++c)
      for (std::size_t i = b; i < e; ++i) {
        const std::size_t k = c * n + i;
        double ep = 0, ev = 0;
        for (int j = 0; j < 7; ++j) {
          ep += dp_e[j] * w.kp[static_cast<std::size_t>(j)][k];
          ev += dp_e[j] * w.kv[static_cast<std::size_t>(j)][k];
        }
        const double sp = ao.atol + ao.rtol * std::max(std::abs(w.p[c][i]), std::abs(w.tmp_p[k]));
        const double sv = ao.atol + ao.rtol * std::max(std::abs(w.v[c][i]), std::abs(w.tmp_v[k]));
        sum += (h * ep / sp) * (h * ep / sp) + (h * ev / sv) * (h * ev / sv);
      }
    return sum;
  });
  return std::sqrt(err2 / static_cast<double>(std::max<std::size_t>(2 * dims * n, 1)));
}

/// Takes the 5th-order solution as the new state and sizes the next step.
void accept(StepContext& step, double h, double grow) {
  MechanicsWorkspace& w = step.w;
  const AdaptiveOptions& ao = step.options.adaptive;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  step.finish(vertex_pass(n, w.threads, [&](std::size_t i) {
    bool ok = true;
    for (std::size_t c = 0; c < dims; ++c) {
      w.p[c][i] = w.tmp_p[c * n + i];
      w.v[c][i] = w.tmp_v[c * n + i];
      ok = ok & finite(w.p[c][i]) & finite(w.v[c][i]);
    }
    return ok;
  }));
  std::swap(w.kp[0], w.kp[6]);  // first same as last
  std::swap(w.kv[0], w.kv[6]);
  step.last_dt = h;
  step.time += h;
  w.next_dt = std::clamp(h * std::clamp(grow, 0.2, 5.0), ao.dt_min, ao.dt_max);
}
}  // namespace

// Adaptive Dormand-Prince: steps of size h are tried, and shrunk, until the error
// estimate meets the tolerances (or taken as they are with fixed_step).
void dopri5_step(StepContext& step) {
  MechanicsWorkspace& w = step.w;
  const AdaptiveOptions& ao = step.options.adaptive;
  resize_stages(w, static_cast<std::size_t>(step.dim) * w.n);
  const StateRef stage = w.scratch_state(step.dim);
  first_stage(step);
  double h = first_try(step);
  for (;;) {
    TC_REQUIRE(ao.fixed_step || h >= ao.dt_min, NumericalError,
               "Mechanics: step " << step.steps << " (t = " << step.time
                                  << "): dopri5 needs a step below dt_min = " << ao.dt_min
                                  << " to meet rtol = " << ao.rtol << ", atol = " << ao.atol);
    stages(step, stage, h);
    const double err = error_norm(step, h);
    const double grow = err > 0 ? ao.safety * std::pow(err, -0.2) : 5.0;
    if (ao.fixed_step || (std::isfinite(err) && err <= 1.0)) {
      accept(step, h, grow);
      return;
    }
    ++step.rejected;
    h *= std::clamp(std::isfinite(grow) ? grow : 0.2, 0.2, 1.0);
  }
}

}  // namespace topocoll::detail
