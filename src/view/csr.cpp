#include "topocoll/view/csr.hpp"

#include <algorithm>

namespace topocoll {

void Csr::push_row(std::span<const Index> row) {
  indices.insert(indices.end(), row.begin(), row.end());
  offsets.push_back(static_cast<std::int64_t>(indices.size()));
}

Csr Csr::transpose(std::size_t columns) const {
  Csr t;
  t.offsets.assign(columns + 1, 0);
  for (Index j : indices) ++t.offsets[static_cast<std::size_t>(j) + 1];
  for (std::size_t j = 0; j < columns; ++j) t.offsets[j + 1] += t.offsets[j];
  t.indices.resize(indices.size());
  std::vector<std::int64_t> cursor(t.offsets.begin(), t.offsets.end() - 1);
  // Rows are visited in increasing order, so every transposed row comes out sorted.
  for (std::size_t i = 0; i < rows(); ++i)
    for (Index j : row(i))
      t.indices[static_cast<std::size_t>(cursor[static_cast<std::size_t>(j)]++)] = static_cast<Index>(i);
  return t;
}

Csr compose_distinct(const Csr& a, const Csr& b, std::size_t b_columns, bool exclude_self) {
  Csr out;
  out.offsets.reserve(a.rows() + 1);
  // A stamp per target column marks "already listed for this row" without clearing.
  std::vector<std::int64_t> stamp(b_columns, -1);
  std::vector<Index> scratch;
  for (std::size_t i = 0; i < a.rows(); ++i) {
    scratch.clear();
    for (Index mid : a.row(i)) {
      for (Index j : b.row(static_cast<std::size_t>(mid))) {
        if (exclude_self && static_cast<std::size_t>(j) == i) continue;
        if (stamp[static_cast<std::size_t>(j)] == static_cast<std::int64_t>(i)) continue;
        stamp[static_cast<std::size_t>(j)] = static_cast<std::int64_t>(i);
        scratch.push_back(j);
      }
    }
    std::sort(scratch.begin(), scratch.end());
    out.push_row(scratch);
  }
  return out;
}

Stencil find_stencil(const Csr& relation) {
  Stencil out;
  const std::size_t rows = relation.rows();
  if (rows < 16) return out;
  auto pattern = [&](std::size_t i) {
    std::vector<std::int64_t> d;
    for (Index j : relation.row(i)) d.push_back(static_cast<std::int64_t>(j) - static_cast<std::int64_t>(i));
    return d;
  };
  // Candidates from evenly spread rows; the one most of them share wins.
  std::vector<std::vector<std::int64_t>> samples;
  for (std::size_t k = 1; k <= 15; ++k) samples.push_back(pattern(rows * k / 16));
  std::size_t best = 0, best_votes = 0;
  for (std::size_t a = 0; a < samples.size(); ++a) {
    const auto votes = static_cast<std::size_t>(std::count(samples.begin(), samples.end(), samples[a]));
    if (votes > best_votes || (votes == best_votes && samples[a].size() > samples[best].size())) {
      best = a;
      best_votes = votes;
    }
  }
  const std::vector<std::int64_t>& d = samples[best];
  if (d.empty()) return out;
  out.regular.assign(rows, 0);
  for (std::size_t i = 0; i < rows; ++i) {
    const auto row = relation.row(i);
    if (row.size() != d.size()) continue;
    bool same = true;
    for (std::size_t k = 0; k < d.size() && same; ++k)
      same = static_cast<std::int64_t>(row[k]) - static_cast<std::int64_t>(i) == d[k];
    if (same) {
      out.regular[i] = 1;
      ++out.regular_rows;
    }
  }
  if (2 * out.regular_rows < rows) return Stencil{};
  out.deltas = d;
  return out;
}

}  // namespace topocoll
