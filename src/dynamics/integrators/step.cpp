#include "dynamics/integrators/step.hpp"

#include <cmath>
#include <string>

#include "core/check.hpp"

namespace topocoll::detail {

void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRef& s, const char* what) {
  const auto i = static_cast<std::size_t>(vertex);
  const char* name = nullptr;
  for (int c = 0; c < s.dim && !name; ++c) {
    if (!std::isfinite(s.p[static_cast<std::size_t>(c)][i]))
      name = position_names[c];
    else if (!std::isfinite(s.v[static_cast<std::size_t>(c)][i]))
      name = velocity_names[c];
  }
  TC_FAIL(NumericalError, "Mechanics: step " << step << " (t = " << time << "): vertex " << vertex << ": "
                                             << (name ? std::string(name) + " is not finite"
                                                      : std::string(what) + " is not finite")
                                             << "; the run stops (a smaller dt or implicit_euler may help)");
}

void StepContext::forces(const StateRef& s, double t, VectorRef out) const {
  const std::int64_t bad = accelerations(w.net, model, s, t, w.mass, out, w.threads);
  if (bad >= 0) non_finite(steps, time, bad, s, "the spring force");
}

void StepContext::finish(std::int64_t bad) const {
  // last_dt is still the previous step's: for fixed steps, time + last_dt is where this one ends.
  if (bad >= 0) non_finite(steps + 1, time + last_dt, bad, w.current(dim), "the state");
}

}  // namespace topocoll::detail
