#pragma once
// What the scenes share: the checks of their numeric options (the message names the
// scene and the option) and the wall time of their phases.
#include <chrono>
#include <cmath>

#include "core/check.hpp"

namespace topocoll::detail {

inline void require_positive(const char* scene, const char* what, double x) {
  TC_REQUIRE(std::isfinite(x) && x > 0, ValueError,
             scene << ": " << what << " = " << x << " must be finite and > 0");
}

inline void require_non_negative(const char* scene, const char* what, double x) {
  TC_REQUIRE(std::isfinite(x) && x >= 0, ValueError,
             scene << ": " << what << " = " << x << " must be finite and >= 0");
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace topocoll::detail
