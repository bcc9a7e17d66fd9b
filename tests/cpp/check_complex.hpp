#pragma once
// Test helpers: every mutation in the tests is followed by a validity check and the
// exact cell counts.
#include <catch2/catch.hpp>

#include <algorithm>

#include "topocoll/complex/complex.hpp"

namespace topocoll::testing {

/// The complex's view (derived from the one before its last sewing or edit, where it
/// had one) is the one a fresh snapshot of its map gives.
inline void require_fresh_view(const Complex& c) {
  if (c.dimension() < 2) return;
  const auto a = c.view();
  const auto b = c.copy().view();
  for (int d = 1; d <= c.dimension(); ++d) REQUIRE(a->faces(d) == b->faces(d));
  REQUIRE(a->loops() == b->loops());
  const auto sa = a->top_orientation(), sb = b->top_orientation();
  REQUIRE(std::equal(sa.begin(), sa.end(), sb.begin(), sb.end()));
}

inline void require_valid(const Complex& c, Counts expected) {
  INFO("validation: " << c.validation_report());
  REQUIRE(c.is_valid());
  const Counts got = c.counts();
  for (int d = 0; d <= 3; ++d) {
    INFO("dimension " << d);
    REQUIRE(got[d] == expected[d]);
  }
  require_fresh_view(c);
}

inline std::vector<Index> as_vector(std::span<const Index> s) {
  return {s.begin(), s.end()};
}

}  // namespace topocoll::testing
