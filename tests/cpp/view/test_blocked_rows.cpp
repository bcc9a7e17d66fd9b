#include <catch2/catch.hpp>

#include <numeric>
#include <random>
#include <set>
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

TEST_CASE("blocked rows: random replacements over several spines, and the rows they no longer share") {
  const std::size_t spine_rows = Rows::block_rows * Rows::spine_blocks;
  std::mt19937 random(11);
  auto expected = reference(2 * spine_rows + 300);
  Rows rows = blocked(expected);
  for (int round = 0; round < 12; ++round) {
    INFO("round " << round);
    // Grow or shrink across a spine boundary now and then, replace a few rows anywhere.
    std::size_t n = expected.size();
    if (round % 4 == 1) n += spine_rows / 2 + 17;
    if (round % 4 == 3) n -= std::min(n - 1, spine_rows / 2 + 5);
    std::set<std::size_t> picked;
    for (int k = 0; k < 6; ++k) picked.insert(random() % n);
    for (std::size_t i = expected.size(); i < n; ++i) picked.insert(i);
    std::vector<Rows::Replacement> changes;
    auto next = expected;
    next.resize(n);
    for (std::size_t i : picked) {
      // Now and then the same contents: a row rebuilt but equal.
      std::vector<int> values = i < expected.size() && random() % 3 == 0
                                    ? expected[i]
                                    : std::vector<int>{static_cast<int>(round), static_cast<int>(i)};
      changes.push_back({i, values});
      next[i] = values;
    }
    const Rows after = rows.with(n, changes);
    require_rows(after, next);
    require_rows(rows, expected);
    // Every row that differs is visited, with `same` false; a visited row is in a changed block.
    std::set<std::size_t> visited;
    after.for_each_unshared_row(rows, [&](std::size_t i, bool same) {
      visited.insert(i);
      const bool equal = i < n && i < expected.size() && next[i] == expected[i];
      REQUIRE(same == equal);
    });
    for (std::size_t i = 0; i < std::max(n, expected.size()); ++i) {
      const bool differs = i >= n || i >= expected.size() || next[i] != expected[i];
      if (differs) REQUIRE(visited.count(i) == 1);
    }
    REQUIRE(visited.size() <= (picked.size() + 2) * Rows::block_rows + std::max(n, expected.size()) -
                                  std::min(n, expected.size()) + Rows::block_rows);
    rows = std::move(rows).with(n, changes);
    require_rows(rows, next);
    expected = std::move(next);
  }
}
