#include <catch2/catch.hpp>

#include <numeric>
#include <stdexcept>

#include "topocoll/view/blocked_rows.hpp"

using topocoll::BlockedRows;

namespace {

using Rows = BlockedRows<int>;

/// Row i holds i % 5 entries, 10 * i + k: rows of every size, blocks of uneven fill.
std::vector<std::vector<int>> reference(std::size_t rows) {
  std::vector<std::vector<int>> out(rows);
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t k = 0; k < i % 5; ++k) out[i].push_back(static_cast<int>(10 * i + k));
  return out;
}

Rows blocked(const std::vector<std::vector<int>>& rows) {
  std::vector<std::int64_t> offsets{0};
  std::vector<int> values;
  for (const auto& r : rows) {
    values.insert(values.end(), r.begin(), r.end());
    offsets.push_back(static_cast<std::int64_t>(values.size()));
  }
  return Rows(offsets, values);
}

void require_rows(const Rows& got, const std::vector<std::vector<int>>& expected) {
  REQUIRE(got.rows() == expected.size());
  std::size_t nnz = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto r = got.row(i);
    REQUIRE(std::vector<int>(r.begin(), r.end()) == expected[i]);
    nnz += expected[i].size();
  }
  REQUIRE(got.nnz() == nnz);
  std::vector<std::int64_t> offsets;
  std::vector<int> values;
  got.flatten(offsets, values);
  REQUIRE(offsets.size() == expected.size() + 1);
  REQUIRE(values.size() == nnz);
}

}  // namespace

TEST_CASE("blocked rows: the rows of a flat CSR, over several blocks") {
  const auto ref = reference(3 * Rows::block_rows + 7);
  require_rows(blocked(ref), ref);
  require_rows(blocked({}), {});
}

TEST_CASE("blocked rows: replacing rows leaves the rows before the change as they were") {
  const std::size_t n = 3 * Rows::block_rows + 7;
  const auto ref = reference(n);
  const Rows before = blocked(ref);
  auto expected = ref;
  std::vector<Rows::Replacement> changes;
  for (std::size_t i : {std::size_t{0}, Rows::block_rows - 1, Rows::block_rows, n - 1}) {
    changes.push_back({i, {-1, -2, -3, -4, -5, -6, -7}});
    expected[i] = {-1, -2, -3, -4, -5, -6, -7};
  }
  SECTION("same count, copied from a view another reader holds") {
    const Rows after = before.with(n, changes);
    require_rows(after, expected);
    require_rows(before, ref);
  }
  SECTION("growing: every new row is given") {
    changes.pop_back();
    expected.pop_back();
    expected.push_back(ref[n - 1]);
    for (std::size_t i = n; i < n + Rows::block_rows + 3; ++i) {
      changes.push_back({i, {static_cast<int>(i)}});
      expected.push_back({static_cast<int>(i)});
    }
    require_rows(before.with(expected.size(), changes), expected);
    require_rows(before, ref);
  }
  SECTION("shrinking across a block boundary, taking the blocks of rows no one else reads") {
    const std::size_t m = Rows::block_rows + 2;
    changes.resize(3);  // those below m
    expected.resize(m);
    Rows taken = blocked(ref);
    require_rows(std::move(taken).with(m, changes), expected);
  }
  SECTION("a new row without its contents is a logic error") {
    std::vector<Rows::Replacement> none;
    REQUIRE_THROWS_AS(before.with(n + 1, none), std::logic_error);
  }
}
