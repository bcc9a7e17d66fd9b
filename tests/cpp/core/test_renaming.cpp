// Renaming: the sparse record of the ids a topology change changed.
#include <catch2/catch.hpp>

#include "topocoll/core/error.hpp"
#include "topocoll/core/renaming.hpp"

using namespace topocoll;
using Change = Renaming::Change;

TEST_CASE("renaming: unlisted ids keep theirs, listed ones move or go") {
  // 5 vertices; 1 removed, 4 moved into 1, and a new vertex (provisional id 5) moved into 4.
  const Renaming r({5, 0, 0, 0}, {5, 0, 0, 0}, {std::vector<Change>{{1, -1}, {4, 1}, {5, 4}}});
  REQUIRE(r(0, 0) == 0);
  REQUIRE(r(0, 1) == -1);
  REQUIRE(r(0, 2) == 2);
  REQUIRE(r(0, 4) == 1);
  REQUIRE(r(0, 5) == 4);
  REQUIRE(r(0, 9) == -1);
  REQUIRE(r.table(0) == std::vector<Index>{0, -1, 2, 3, 1});
  REQUIRE(!r.identity());
  REQUIRE(Renaming({3, 2, 0, 0}).identity());
}

TEST_CASE("renaming: composing two changes follows every id through both") {
  const Renaming first({4, 0, 0, 0}, {3, 0, 0, 0}, {std::vector<Change>{{0, -1}, {3, 0}}});
  const Renaming second({3, 0, 0, 0}, {2, 0, 0, 0}, {std::vector<Change>{{0, 1}, {1, -1}, {2, 0}}});
  const Renaming both = first.then(second);
  for (Index x = 0; x < 4; ++x) {
    const Index mid = first(0, x);
    REQUIRE(both(0, x) == (mid < 0 ? -1 : second(0, mid)));
  }
  REQUIRE(both.before()[0] == 4);
  REQUIRE(both.after()[0] == 2);
}

TEST_CASE("renaming: unsorted or out-of-range changes are refused") {
  REQUIRE_THROWS_AS(Renaming({3, 0, 0, 0}, {3, 0, 0, 0}, {std::vector<Change>{{2, 0}, {1, 0}}}), ValueError);
  REQUIRE_THROWS_AS(Renaming({3, 0, 0, 0}, {2, 0, 0, 0}, {std::vector<Change>{{0, 2}}}), ValueError);
  REQUIRE_THROWS_AS(Renaming({3, 0, 0, 0})(4, 0), IndexError);
}
