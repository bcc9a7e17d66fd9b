#include "dynamics/integrators/step.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "dynamics/stability.hpp"

#include "core/check.hpp"

namespace topocoll::detail {

namespace {
template <class T>
[[noreturn]] void report_non_finite(std::int64_t step, double time, std::int64_t vertex,
                                    const StateRefT<T>& s, const char* what, const std::string& hint) {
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
                                             << "; the run stops. " << hint);
}
}  // namespace

void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRef& s, const char* what,
                const std::string& hint) {
  report_non_finite(step, time, vertex, s, what, hint);
}

void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRefT<float>& s,
                const char* what, const std::string& hint) {
  report_non_finite(step, time, vertex, s, what, hint);
}

std::string StepContext::stability_hint() const {
  const StiffestMode mode = stiffest_mode(w.net, model, w.mass);
  const Integrator integrator = options.integrator;
  const double limit = stable_dt(integrator, mode);
  std::ostringstream o;
  o.precision(3);
  o << name(integrator) << " at dt = " << options.dt() << "; at this stiffness (omega <= " << mode.omega
    << " from k and the masses, damping ratio " << mode.zeta << ") the stability table gives ";
  if (std::isinf(limit))
    o << "no limit: the cause is elsewhere (a degenerate spring, coincident vertices?)";
  else if (limit == 0)
    o << "no stable dt without damping: use symplectic_euler, verlet or implicit_euler";
  else
    o << "dt < " << limit << (options.dt() >= limit ? ": take a smaller dt, or implicit_euler" : "");
  return o.str();
}

}  // namespace topocoll::detail
