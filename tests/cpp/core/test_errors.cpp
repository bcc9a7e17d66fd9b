#include <catch2/catch.hpp>

#include "core/check.hpp"

using namespace topocoll;

TEST_CASE("checks throw the named error with the source place appended") {
  auto fails = [] { TC_REQUIRE(1 + 1 == 3, ValueError, "arithmetic: " << 1 << " + " << 1 << " is not 3"); };
  CHECK_THROWS_AS(fails(), ValueError);
  CHECK_THROWS_WITH(fails(),
                    Catch::StartsWith("arithmetic: 1 + 1 is not 3 [") && Catch::Contains("test_errors.cpp:"));
  // The hierarchy that the Python binding maps to its exceptions.
  CHECK_THROWS_AS(throw TypeError("x"), ValueError);
  CHECK_THROWS_AS(throw TopologyError("x"), ValueError);
  CHECK_THROWS_AS(throw KeyError("x"), std::out_of_range);
  CHECK_THROWS_AS(throw IndexError("x"), std::out_of_range);
  int evaluated = 0;
  TC_REQUIRE(true, ValueError, "never built " << ++evaluated);
  REQUIRE(evaluated == 0);
}
