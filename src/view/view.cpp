#include "topocoll/view/view.hpp"

#include <algorithm>
#include <type_traits>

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

namespace {
/// The flat form in `cache`, assembled by `fill` under `mutex` by the first reader.
template <class Cache, class Fill>
const auto& assembled_once(std::mutex& mutex, const Cache& cache, Fill&& fill) {
  if (const auto* ready = cache.ready.load(std::memory_order_acquire)) return *ready;
  std::lock_guard lock(mutex);
  if (!cache.owned) {
    cache.owned = std::make_unique<std::remove_cvref_t<decltype(*cache.owned)>>();
    fill(*cache.owned);
  }
  cache.ready.store(cache.owned.get(), std::memory_order_release);
  return *cache.owned;
}
}  // namespace

const Csr& View::flat(const BlockedRows<Index>& rows, const Flat<Csr>& cache) const {
  return assembled_once(cache_mutex_, cache, [&](Csr& out) { rows.flatten(out.offsets, out.indices); });
}

const Csr& View::faces(int d) const {
  check_dim(d, 1, dimension_, "View::faces");
  const auto i = static_cast<std::size_t>(d);
  return flat(face_rows_[i], faces_flat_[i]);
}

const Csr& View::cofaces(int d) const {
  check_dim(d, 0, dimension_ - 1, "View::cofaces");
  const auto i = static_cast<std::size_t>(d);
  return flat(coface_rows_[i], cofaces_flat_[i]);
}

const Csr& View::loops() const {
  TC_REQUIRE(dimension_ >= 2, IndexError, "View::loops: a " << dimension_ << "-complex has no 2-cells");
  return flat(loop_rows_, loops_flat_);
}

std::span<const std::int8_t> View::top_orientation() const {
  return assembled_once(cache_mutex_, signs_flat_, [&](std::vector<std::int8_t>& out) {
    std::vector<std::int64_t> offsets;
    sign_rows_.flatten(offsets, out);
  });
}

void detail::ViewAccess::finish(View& view) {
  const int D = view.dimension_;
  // The staged flat arrays stay as the flat forms: a fresh view is usually read flat.
  auto publish = [](const auto& flat) { flat.ready.store(flat.owned.get(), std::memory_order_release); };
  auto& faces = view.faces_flat_;
  for (int d = 1; d <= D; ++d) {
    const auto i = static_cast<std::size_t>(d);
    Csr& f = staged(faces[i]);
    view.face_rows_[i] = BlockedRows<Index>(f.offsets, f.indices);
    publish(faces[i]);
    Csr& c = staged(view.cofaces_flat_[i - 1]);
    c = f.transpose(static_cast<std::size_t>(view.counts_[d - 1]));
    view.coface_rows_[i - 1] = BlockedRows<Index>(c.offsets, c.indices);
    publish(view.cofaces_flat_[i - 1]);
  }
  if (D >= 2) {
    const Csr& l = staged(view.loops_flat_);
    view.loop_rows_ = BlockedRows<Index>(l.offsets, l.indices);
    publish(view.loops_flat_);
  }
  const Csr& top = staged(faces[static_cast<std::size_t>(D)]);
  const auto& signs = staged(view.signs_flat_);
  if (signs.size() == top.indices.size()) {
    view.sign_rows_ = BlockedRows<std::int8_t>(top.offsets, signs);
    publish(view.signs_flat_);
  }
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
    result = distinct_rows(faces(from));
  } else if (to == from + 1) {
    result = distinct_rows(cofaces(from));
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
  std::size_t total = loop_rows_.bytes() + sign_rows_.bytes();
  for (const auto& r : face_rows_) total += r.bytes();
  for (const auto& r : coface_rows_) total += r.bytes();
  auto flat_bytes = [](const auto& f) {
    const auto* p = f.ready.load(std::memory_order_acquire);
    if constexpr (std::is_same_v<std::decay_t<decltype(*p)>, Csr>)
      return p ? p->bytes() : 0;
    else
      return p ? p->capacity() : 0;
  };
  total += flat_bytes(loops_flat_) + flat_bytes(signs_flat_);
  for (const auto& f : faces_flat_) total += flat_bytes(f);
  for (const auto& f : cofaces_flat_) total += flat_bytes(f);
  std::lock_guard lock(cache_mutex_);
  for (const auto& [k, c] : incident_cache_) total += c->bytes();
  for (const auto& [k, c] : neighbor_cache_) total += c->bytes();
  for (const auto& [k, s] : stencil_cache_) total += s->regular.capacity() + s->deltas.capacity() * 8;
  return total;
}

}  // namespace topocoll
