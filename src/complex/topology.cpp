#include "topocoll/complex/topology.hpp"

#include <algorithm>
#include <numeric>

#include "core/check.hpp"
#include "core/union_find.hpp"
#include "topocoll/complex/complex.hpp"
#include "view/incident_rows.hpp"

namespace topocoll {

Components connected_components(const View& view) {
  const auto n0 = static_cast<std::size_t>(view.count(0));
  detail::UnionFind uf(n0);
  if (view.dimension() >= 1) {
    const Csr& edges = view.faces(1);
    for (std::size_t e = 0; e < edges.rows(); ++e) uf.unite(edges.row(e)[0], edges.row(e)[1]);
  }
  Components out;
  out.vertex_label.assign(n0, -1);
  std::vector<Index> label_of_root(n0, -1);
  for (std::size_t v = 0; v < n0; ++v) {
    const auto r = static_cast<std::size_t>(uf.find(static_cast<Index>(v)));
    if (label_of_root[r] < 0) label_of_root[r] = static_cast<Index>(out.count++);
    out.vertex_label[v] = label_of_root[r];
  }
  return out;
}

CellId euler_characteristic(const View& view) {
  CellId chi = 0;
  for (int d = 0; d <= view.dimension(); ++d) chi += (d % 2 == 0 ? 1 : -1) * view.count(d);
  return chi;
}

CellId rank_gf2(const Csr& columns, std::size_t rows) {
  // Standard column reduction: each column is reduced by the columns whose lowest
  // entry it shares; the rank is the number of columns left non-zero.
  std::vector<std::vector<Index>> reduced(columns.rows());
  std::vector<Index> owner(rows, -1);
  std::vector<Index> merged;
  CellId rank = 0;
  for (std::size_t j = 0; j < columns.rows(); ++j) {
    std::vector<Index>& col = reduced[j];
    auto r = columns.row(j);
    col.assign(r.begin(), r.end());
    std::sort(col.begin(), col.end());
    // Keep the entries of odd multiplicity.
    std::vector<Index> odd;
    for (std::size_t k = 0; k < col.size();) {
      std::size_t m = k;
      while (m < col.size() && col[m] == col[k]) ++m;
      if ((m - k) % 2 == 1) odd.push_back(col[k]);
      k = m;
    }
    col.swap(odd);
    while (!col.empty()) {
      const Index low = col.back();
      const Index other = owner[static_cast<std::size_t>(low)];
      if (other < 0) break;
      const auto& add = reduced[static_cast<std::size_t>(other)];
      merged.clear();
      std::set_symmetric_difference(col.begin(), col.end(), add.begin(), add.end(),
                                    std::back_inserter(merged));
      col.swap(merged);
    }
    if (!col.empty()) {
      owner[static_cast<std::size_t>(col.back())] = static_cast<Index>(j);
      ++rank;
    }
  }
  return rank;
}

std::vector<CellId> boundary_ranks(const View& view) {
  const int D = view.dimension();
  std::vector<CellId> rank(static_cast<std::size_t>(D) + 2, 0);
  if (D >= 1) rank[1] = view.count(0) - connected_components(view).count;
  if (D >= 2) {
    // Top dimension: the kernel of the boundary of D-cells is spanned by the
    // components (through shared (D-1)-cells) that have no boundary (D-1)-cell.
    const Csr& sides = view.cofaces(D - 1);
    const auto nD = static_cast<std::size_t>(view.count(D));
    detail::UnionFind uf(nD);
    std::vector<std::uint8_t> open(nD, 0);
    for (std::size_t f = 0; f < sides.rows(); ++f) {
      auto s = sides.row(f);
      if (s.size() == 1) open[static_cast<std::size_t>(s[0])] = 1;
      if (s.size() == 2) uf.unite(s[0], s[1]);
    }
    std::vector<std::uint8_t> root_open(nD, 0);
    for (std::size_t c = 0; c < nD; ++c)
      if (open[c]) root_open[static_cast<std::size_t>(uf.find(static_cast<Index>(c)))] = 1;
    CellId closed = 0;
    for (std::size_t c = 0; c < nD; ++c)
      if (uf.find(static_cast<Index>(c)) == static_cast<Index>(c) && !root_open[c]) ++closed;
    rank[static_cast<std::size_t>(D)] = static_cast<CellId>(nD) - closed;
  }
  for (int d = 2; d < D; ++d)
    rank[static_cast<std::size_t>(d)] = rank_gf2(view.faces(d), static_cast<std::size_t>(view.count(d - 1)));
  return rank;
}

std::vector<CellId> betti_numbers(const View& view) {
  const auto rank = boundary_ranks(view);
  std::vector<CellId> betti;
  for (int d = 0; d <= view.dimension(); ++d)
    betti.push_back(view.count(d) - rank[static_cast<std::size_t>(d)] -
                    rank[static_cast<std::size_t>(d) + 1]);
  return betti;
}

std::vector<CellId> boundary_cells(const View& view, int d) {
  const int D = view.dimension();
  TC_REQUIRE(d >= 0 && d <= D, IndexError, "boundary: dimension " << d << " is not in 0.." << D);
  if (D == 0) return {};  // points bound nothing
  // Read row by row from the view's blocks: no relation is built for all cells, so
  // the boundary right after an edit costs what the boundary test reads.
  std::vector<CellId> free_cells;
  const auto sides = static_cast<std::size_t>(view.count(D - 1));
  for (std::size_t f = 0; f < sides; ++f)
    if (view.cofaces_of(D - 1, f).size() == 1) free_cells.push_back(static_cast<CellId>(f));
  if (d == D - 1) return free_cells;
  std::vector<std::uint8_t> hit(static_cast<std::size_t>(view.count(d)), 0);
  std::vector<Index> row, scratch;
  for (CellId f : free_cells) {
    detail::incident_row(view, D - 1, d, static_cast<std::size_t>(f), row, scratch);
    for (Index x : row) hit[static_cast<std::size_t>(x)] = 1;
  }
  std::vector<CellId> out;
  for (std::size_t i = 0; i < hit.size(); ++i)
    if (hit[i]) out.push_back(static_cast<CellId>(i));
  return out;
}

}  // namespace topocoll
