#include "dynamics/integrators/step.hpp"

#include <cmath>
#include <string>

#include "core/check.hpp"

namespace topocoll::detail {

namespace {
template <class T>
[[noreturn]] void report_non_finite(std::int64_t step, double time, std::int64_t vertex,
                                    const StateRefT<T>& s, const char* what) {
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
}  // namespace

void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRef& s, const char* what) {
  report_non_finite(step, time, vertex, s, what);
}

void non_finite(std::int64_t step, double time, std::int64_t vertex, const StateRefT<float>& s,
                const char* what) {
  report_non_finite(step, time, vertex, s, what);
}

}  // namespace topocoll::detail
