#pragma once
// The scheduler's random numbers: splitmix64 as a counter-based stream, so that every
// choice depends on (seed, step, purpose) only, never on threads or enumeration order.
#include <cstdint>

namespace topocoll::detail {

inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline std::uint64_t draw(std::uint64_t seed, std::int64_t step, std::uint64_t purpose) {
  return mix(mix(mix(seed) ^ static_cast<std::uint64_t>(step)) ^ purpose);
}

/// Uniform in (0, 1) from 64 random bits.
inline double uniform(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

}  // namespace topocoll::detail
