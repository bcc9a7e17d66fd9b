#pragma once
// What the scenes share: the checks of their numeric options (the message names the
// scene and the option), the wall time of their phases, and the distances of vertex
// pairs (the fold's end vertices and their partners).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <utility>

#include "core/check.hpp"
#include "topocoll/complex/complex.hpp"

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

/// The smallest and the largest distance between the two vertices of each pair, from
/// the position fields (infinity and 0 for no pairs). O(pairs).
inline std::pair<double, double> pair_distance_range(const Complex& c,
                                                     std::span<const std::pair<Index, Index>> pairs) {
  static const char* names[3] = {"px", "py", "pz"};
  const int E = c.embedding_dimension();
  std::array<std::span<const double>, 3> p{};
  for (int a = 0; a < E; ++a) p[static_cast<std::size_t>(a)] = c.field(0, names[a]).values<const double>();
  double nearest2 = std::numeric_limits<double>::infinity(), farthest2 = 0;
  for (const auto& [u, v] : pairs) {
    double d2 = 0;
    for (int a = 0; a < E; ++a) {
      const double d = p[static_cast<std::size_t>(a)][static_cast<std::size_t>(u)] -
                       p[static_cast<std::size_t>(a)][static_cast<std::size_t>(v)];
      d2 += d * d;
    }
    nearest2 = std::min(nearest2, d2);
    farthest2 = std::max(farthest2, d2);
  }
  return {std::sqrt(nearest2), std::sqrt(farthest2)};
}

}  // namespace topocoll::detail
