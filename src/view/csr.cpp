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
    for (Index j : row(i)) t.indices[static_cast<std::size_t>(cursor[static_cast<std::size_t>(j)]++)] = static_cast<Index>(i);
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

}  // namespace topocoll
