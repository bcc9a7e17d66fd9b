#pragma once
// Test helpers: every mutation in the tests is followed by a validity check and the
// exact cell counts.
#include <catch2/catch.hpp>

#include "topocoll/complex/complex.hpp"

namespace topocoll::testing {

inline void require_valid(const Complex& c, Counts expected) {
  INFO("validation: " << c.validation_report());
  REQUIRE(c.is_valid());
  const Counts got = c.counts();
  for (int d = 0; d <= 3; ++d) {
    INFO("dimension " << d);
    REQUIRE(got[d] == expected[d]);
  }
}

inline std::vector<Index> as_vector(std::span<const Index> s) { return {s.begin(), s.end()}; }

}  // namespace topocoll::testing
