#include "topocoll/view/view.hpp"

#include <algorithm>

#include "core/check.hpp"
#include "view/view_access.hpp"

namespace topocoll {

View::View(int dimension, std::uint64_t topology_version)
    : dimension_(dimension), topology_version_(topology_version) {}

void View::check_dim(int d, int lo, int hi, const char* what) const {
  TC_REQUIRE(d >= lo && d <= hi, IndexError,
             what << ": dimension " << d << " is not in " << lo << ".." << hi << " for this " << dimension_
                  << "-complex");
}

const Csr& View::faces(int d) const {
  check_dim(d, 1, dimension_, "View::faces");
  return faces_[static_cast<std::size_t>(d)];
}

const Csr& View::cofaces(int d) const {
  check_dim(d, 0, dimension_ - 1, "View::cofaces");
  return cofaces_[static_cast<std::size_t>(d)];
}

const Csr& View::loops() const {
  TC_REQUIRE(dimension_ >= 2, IndexError, "View::loops: a " << dimension_ << "-complex has no 2-cells");
  return loops_;
}

void detail::ViewAccess::finish(View& view) {
  for (int d = 0; d < view.dimension_; ++d)
    view.cofaces_[static_cast<std::size_t>(d)] =
        view.faces_[static_cast<std::size_t>(d + 1)].transpose(static_cast<std::size_t>(view.counts_[d]));
}

namespace {
Csr distinct_rows(const Csr& in) {
  Csr out;
  out.offsets.reserve(in.offsets.size());
  out.indices.reserve(in.indices.size());
  std::vector<Index> row;
  for (std::size_t i = 0; i < in.rows(); ++i) {
    auto r = in.row(i);
    row.assign(r.begin(), r.end());
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    out.push_row(row);
  }
  return out;
}
}  // namespace

const Csr& View::incident(int from, int to) const {
  check_dim(from, 0, dimension_, "View::incident");
  check_dim(to, 0, dimension_, "View::incident");
  TC_REQUIRE(from != to, ValueError, "View::incident: a cell is not incident to cells of its own dimension");
  {
    std::lock_guard lock(cache_mutex_);
    if (auto it = incident_cache_.find({from, to}); it != incident_cache_.end()) return *it->second;
  }
  // Compose one dimension at a time; the recursive calls fill the cache themselves.
  Csr result;
  if (to == from - 1) {
    result = distinct_rows(faces_[static_cast<std::size_t>(from)]);
  } else if (to == from + 1) {
    result = distinct_rows(cofaces_[static_cast<std::size_t>(from)]);
  } else {
    const int step = to < from ? from - 1 : from + 1;
    const Csr& first = incident(from, step);
    const Csr& rest = incident(step, to);
    result = compose_distinct(first, rest, static_cast<std::size_t>(counts_[to]), false);
  }
  std::lock_guard lock(cache_mutex_);
  auto& slot = incident_cache_[{from, to}];
  if (!slot) slot = std::make_unique<Csr>(std::move(result));
  return *slot;
}

const Csr& View::neighbors(int n, int p) const {
  check_dim(n, 0, dimension_, "View::neighbors");
  check_dim(p, 0, dimension_, "View::neighbors");
  TC_REQUIRE(n != p, ValueError,
             "View::neighbors: p = n = " << n
                                         << " defines no neighbourhood (MGS: p > n shares a p-coface, "
                                            "p < n shares a p-face)");
  {
    std::lock_guard lock(cache_mutex_);
    if (auto it = neighbor_cache_.find({n, p}); it != neighbor_cache_.end()) return *it->second;
  }
  // Both cases of the MGS definition are "share a p-cell": up or down to p, then back.
  Csr result = compose_distinct(incident(n, p), incident(p, n), static_cast<std::size_t>(counts_[n]), true);
  std::lock_guard lock(cache_mutex_);
  auto& slot = neighbor_cache_[{n, p}];
  if (!slot) slot = std::make_unique<Csr>(std::move(result));
  return *slot;
}

const Stencil& View::neighbor_stencil(int n, int p) const {
  const Csr& relation = neighbors(n, p);
  {
    std::lock_guard lock(cache_mutex_);
    if (auto it = stencil_cache_.find({n, p}); it != stencil_cache_.end()) return *it->second;
  }
  Stencil found = find_stencil(relation);
  std::lock_guard lock(cache_mutex_);
  auto& slot = stencil_cache_[{n, p}];
  if (!slot) slot = std::make_unique<Stencil>(std::move(found));
  return *slot;
}

std::size_t View::bytes() const {
  std::size_t total = top_orientation_.capacity() + loops_.bytes();
  for (const auto& c : faces_) total += c.bytes();
  for (const auto& c : cofaces_) total += c.bytes();
  std::lock_guard lock(cache_mutex_);
  for (const auto& [k, c] : incident_cache_) total += c->bytes();
  for (const auto& [k, c] : neighbor_cache_) total += c->bytes();
  for (const auto& [k, s] : stencil_cache_) total += s->regular.capacity() + s->deltas.capacity() * 8;
  return total;
}

}  // namespace topocoll
