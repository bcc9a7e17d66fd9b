// detail::incident_row: one row of View::incident(from, to) read from the blocks,
// equal to the composed relation's row for every pair of dimensions and every cell,
// on a view an edit derived (its rows spread over shared and rebuilt blocks).
#include <catch2/catch.hpp>

#include <vector>

#include "topocoll/complex/builders.hpp"
#include "view/incident_rows.hpp"

using namespace topocoll;

TEST_CASE("incident rows read from the blocks equal the view's composed relation") {
  Complex c = sheet(30, 20);
  c.view();
  c.edit([](Editor& ed) { ed.remove(ed.cell(3, 77)); });
  c.edit([](Editor& ed) { ed.split_edge(ed.cell(1, 500)); });
  const auto view = c.view();
  std::vector<Index> row, scratch;
  for (int from = 0; from <= 3; ++from)
    for (int to = 0; to <= 3; ++to) {
      if (from == to) continue;
      INFO("from " << from << " to " << to);
      const Csr& whole = view->incident(from, to);
      for (std::size_t x = 0; x < static_cast<std::size_t>(view->count(from)); ++x) {
        detail::incident_row(*view, from, to, x, row, scratch);
        const auto expected = whole.row(x);
        REQUIRE(std::vector<Index>(expected.begin(), expected.end()) == row);
      }
    }
}
