// Matching patches: per clause a mask of the cells that pass its unary
// constraints (dimension, record type, test, boundary), evaluated column-wise; then
// a backtracking search from each candidate of the anchor clause, binding the other
// clauses through the incidence views (faces, cofaces, incident cells), the cyclic
// lists of 2-cells and edges (every rotation and direction), and the pairs within reach
// for `near` constraints (found once per match call through a grid of buckets). Workers take contiguous
// ranges of anchor candidates and their matches are joined in order: the result does not depend on the thread
// count.
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "rewrite/compile/compiled_patch_data.hpp"
#include "topocoll/complex/complex.hpp"
#include "view/incident_rows.hpp"

namespace topocoll::rewrite::detail {

namespace {

constexpr std::size_t batch_rows = 512;

/// Whether a search reading `rows` rows of a relation over `cells` cells had better
/// read the view's whole relation (composed once per view, then O(1) a row) than
/// compose each row from the blocks: after an edit the view starts with none.
bool reads_most(std::size_t rows, std::size_t cells) {
  return 8 * rows >= cells;
}

/// Centroids of the cells of one dimension where `wanted` is set (the others stay
/// zero: no step reads them), from the vertex positions.
std::vector<std::array<double, 3>> centroids(Complex& complex, int dim,
                                             const std::vector<std::uint8_t>& wanted) {
  const View& view = *complex.view();
  const auto n = static_cast<std::size_t>(view.count(dim));
  std::vector<std::array<double, 3>> out(n, {0, 0, 0});
  // The vertices of an edge or a 2-cell are one row of the view's blocks (a loop);
  // for a volume, the view's whole relation when most volumes are wanted, else the
  // rows of those alone. Either way the vertices are distinct and sorted, summed in
  // that order.
  const std::size_t wanted_count = static_cast<std::size_t>(std::count(wanted.begin(), wanted.end(), 1));
  const Csr* whole = dim > 2 && reads_most(wanted_count, n) ? &view.incident(dim, 0) : nullptr;
  std::vector<Index> buffer, scratch;
  auto vertices_of = [&](std::size_t c) -> std::span<const Index> {
    if (whole) return whole->row(c);
    if (dim <= 2) {
      const auto row = dim == 1 ? view.faces_of(1, c) : view.loop_of(c);
      buffer.assign(row.begin(), row.end());
      std::sort(buffer.begin(), buffer.end());
      buffer.erase(std::unique(buffer.begin(), buffer.end()), buffer.end());
    } else {
      topocoll::detail::incident_row(view, dim, 0, c, buffer, scratch);
    }
    return buffer;
  };
  const char* names[3] = {"px", "py", "pz"};
  std::array<std::span<const double>, 3> p{};
  for (int a = 0; a < 3; ++a)
    if (const Column* c = complex.fields(0).find(names[a]); c && c->type() == FieldType::float64())
      p[static_cast<std::size_t>(a)] = c->values<const double>();
  for (std::size_t c = 0; c < n; ++c) {
    if (!wanted[c]) continue;
    if (dim == 0) {
      for (int a = 0; a < 3; ++a)
        if (!p[static_cast<std::size_t>(a)].empty())
          out[c][static_cast<std::size_t>(a)] = p[static_cast<std::size_t>(a)][c];
      continue;
    }
    const auto row = vertices_of(c);
    for (Index v : row)
      for (int a = 0; a < 3; ++a)
        if (!p[static_cast<std::size_t>(a)].empty())
          out[c][static_cast<std::size_t>(a)] += p[static_cast<std::size_t>(a)][static_cast<std::size_t>(v)];
    for (auto& x : out[c]) x /= static_cast<double>(std::max<std::size_t>(row.size(), 1));
  }
  return out;
}

/// A uniform grid over centroids for queries of radius r, cell size 2r: the occupied
/// buckets in an open-addressing table (a probe is a multiply and a few compares).
class Grid {
 public:
  Grid(const std::vector<std::array<double, 3>>& points, const std::vector<std::uint8_t>& mask, double r)
      : inv_h_(0.5 / r) {
    std::size_t occupied = 0;
    for (std::size_t i = 0; i < points.size(); ++i) occupied += mask[i] ? 1 : 0;
    std::size_t size = 16;
    while (size < 2 * occupied) size *= 2;
    shift_ = 64 - static_cast<int>(std::countr_zero(size));
    slots_.assign(size, Slot{});
    // Count the points of each bucket, lay the buckets out in slot order, then fill
    // them by increasing id: no sort.
    std::vector<std::size_t> slot_of(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!mask[i]) continue;
      const std::uint64_t k = key(cell_of(points[i]));
      std::size_t at = probe_start(k);
      while (slots_[at].end != 0 && slots_[at].key != k) at = (at + 1) & (size - 1);
      slots_[at].key = k;
      ++slots_[at].end;  // a count until the layout below
      slot_of[i] = at;
    }
    std::uint32_t next = 0;
    for (Slot& s : slots_) {
      if (s.end == 0) continue;
      s.begin = next;
      next += s.end;
      s.end = s.begin;  // the fill cursor, the end once filled
    }
    ids_.resize(occupied);
    for (std::size_t i = 0; i < points.size(); ++i)
      if (mask[i]) ids_[slots_[slot_of[i]].end++] = static_cast<Index>(i);
  }
  /// Visits the candidates within r of p (a superset), in a fixed order: buckets
  /// are 2r wide, so [p - r, p + r] meets p's bucket and the one on the side of p
  /// nearer its edge, on each axis: 8 buckets, each by increasing id (a point is in
  /// one bucket: no repeats).
  template <class Visit>
  void around(const std::array<double, 3>& p, Visit&& visit) const {
    const auto c = cell_of(p);
    std::array<long, 3> side;
    for (int a = 0; a < 3; ++a)
      side[static_cast<std::size_t>(a)] =
          p[static_cast<std::size_t>(a)] * inv_h_ - static_cast<double>(c[static_cast<std::size_t>(a)]) < 0.5
              ? -1
              : 1;
    for (long dx : {0L, side[0]})
      for (long dy : {0L, side[1]})
        for (long dz : {0L, side[2]}) {
          const std::uint64_t k = key({c[0] + dx, c[1] + dy, c[2] + dz});
          for (std::size_t at = probe_start(k); slots_[at].end != 0; at = (at + 1) & (slots_.size() - 1))
            if (slots_[at].key == k) {
              for (std::uint32_t x = slots_[at].begin; x < slots_[at].end; ++x) visit(ids_[x]);
              break;
            }
        }
  }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t begin = 0, end = 0;  // end == 0: empty (an occupied bucket holds at least one id)
  };
  std::array<long, 3> cell_of(const std::array<double, 3>& p) const {
    return {static_cast<long>(std::floor(p[0] * inv_h_)), static_cast<long>(std::floor(p[1] * inv_h_)),
            static_cast<long>(std::floor(p[2] * inv_h_))};
  }
  // Cell coordinates packed 21 bits each (wrapping far outside +-10^6 buckets only
  // merges buckets, which the exact distance check then sorts out).
  static std::uint64_t key(const std::array<long, 3>& c) {
    const std::uint64_t m = (1u << 21) - 1;
    return (static_cast<std::uint64_t>(c[0]) & m) | ((static_cast<std::uint64_t>(c[1]) & m) << 21) |
           ((static_cast<std::uint64_t>(c[2]) & m) << 42);
  }
  std::size_t probe_start(std::uint64_t k) const {
    return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  double inv_h_;
  int shift_ = 60;
  std::vector<Slot> slots_;
  std::vector<Index> ids_;
};

/// For each `from` cell (where from_mask is set), the `to` cells (where to_mask is
/// set, other than itself if exclude_self) whose centroids are within r, by increasing
/// id, found through a uniform grid of the to-cells: O(cells masked) for any layout
/// (a sweep along x, tried first before, read whole columns of a wide sheet).
Csr near_pairs(const std::vector<std::array<double, 3>>& from, const std::vector<std::uint8_t>& from_mask,
               const std::vector<std::array<double, 3>>& to, const std::vector<std::uint8_t>& to_mask,
               double r, bool exclude_self) {
  const Grid grid(to, to_mask, r);
  Csr out;
  out.offsets.assign(from.size() + 1, 0);
  std::vector<Index> row;
  for (std::size_t a = 0; a < from.size(); ++a) {
    if (from_mask[a]) {
      row.clear();
      const auto& p = from[a];
      grid.around(p, [&](Index x) {
        const auto& q = to[static_cast<std::size_t>(x)];
        const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        if (dx * dx + dy * dy + dz * dz <= r * r && !(exclude_self && x == static_cast<Index>(a)))
          row.push_back(x);
      });
      std::sort(row.begin(), row.end());
      out.indices.insert(out.indices.end(), row.begin(), row.end());
    }
    out.offsets[a + 1] = static_cast<std::int64_t>(out.indices.size());
  }
  return out;
}

/// How a clause's cell is found once the clauses before it are bound.
struct Step {
  enum class Kind : std::uint8_t { scan, incident, near, lists, sets } kind = Kind::scan;
  int clause = -1;
  int from = -1;  // incident/near: the bound clause it comes from
  double radius = 0;
};

struct Plan {
  std::vector<Step> steps;
  std::vector<std::string> lines;
};

class Search {
 public:
  Search(const CompiledPatchData& p, const Binding& b, Complex& complex, bool describe)
      : p_(p), b_(b), complex_(complex), describe_(describe) {
    view_ = complex.view();
    const std::size_t K = p.clauses.size();
    // Clauses bind distinct cells, except two kept vertices: corners read and left
    // as they are, which may already be one vertex (after one of two surgeries that
    // share an edge, the other's kept corners there are).
    rivals_.resize(K);
    relations_of_.resize(K);
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t j = 0; j < K; ++j)
        if (j != k && p.clauses[j].dim == p.clauses[k].dim &&
            !(p.clauses[j].keep && p.clauses[k].keep && p.clauses[k].dim == 0))
          rivals_[k].push_back(static_cast<int>(j));
    for (std::size_t r = 0; r < p.relations.size(); ++r) {
      relations_of_[static_cast<std::size_t>(p.relations[r].lower)].push_back(static_cast<int>(r));
      if (p.relations[r].upper != p.relations[r].lower)
        relations_of_[static_cast<std::size_t>(p.relations[r].upper)].push_back(static_cast<int>(r));
    }
    masks_.resize(K);
    counts_.resize(K);
    for (std::size_t k = 0; k < K; ++k) compute_mask(k);
    std::array<std::vector<std::uint8_t>, 4> wanted;
    for (const auto& r : p.relations)
      if (r.kind == PatchRelation::Kind::near)
        for (int c : {r.lower, r.upper}) {
          const auto dim = static_cast<std::size_t>(p.clauses[static_cast<std::size_t>(c)].dim);
          const auto& m = masks_[static_cast<std::size_t>(c)];
          if (wanted[dim].empty()) wanted[dim].assign(m.size(), 0);
          for (std::size_t x = 0; x < m.size(); ++x) wanted[dim][x] |= m[x];
        }
    for (int dim = 0; dim < 4; ++dim)
      if (!wanted[static_cast<std::size_t>(dim)].empty())
        centroid_[static_cast<std::size_t>(dim)] =
            centroids(complex, dim, wanted[static_cast<std::size_t>(dim)]);
    make_plan();
    for (const Step& s : plan_.steps)
      if (s.kind == Step::Kind::near) {
        const auto df = static_cast<std::size_t>(p.clauses[static_cast<std::size_t>(s.from)].dim);
        const auto dt = static_cast<std::size_t>(p.clauses[static_cast<std::size_t>(s.clause)].dim);
        // Two clauses that must bind distinct cells: a cell is not its own partner
        // (so an anchor with no other cell in reach is skipped altogether).
        const auto& rivals = rivals_[static_cast<std::size_t>(s.clause)];
        const bool distinct = df == dt && std::find(rivals.begin(), rivals.end(), s.from) != rivals.end();
        near_[{s.from, s.clause}] =
            near_pairs(centroid_[df], masks_[static_cast<std::size_t>(s.from)], centroid_[dt],
                       masks_[static_cast<std::size_t>(s.clause)], s.radius, distinct);
      }
    // The incidence relations the search reads, fetched once (View::incident takes
    // the view's cache mutex, which the workers would otherwise contend for), when
    // the anchors left after the near step read many of their rows.
    const std::size_t starts = anchors().size();
    for (const auto& r : p.relations)
      if (r.kind == PatchRelation::Kind::incident) {
        const int lo = p.clauses[static_cast<std::size_t>(r.lower)].dim,
                  up = p.clauses[static_cast<std::size_t>(r.upper)].dim;
        relations_[static_cast<std::size_t>(up)][static_cast<std::size_t>(lo)] =
            whole_relation(up, lo, starts);
      }
    for (const Step& s : plan_.steps)
      if (s.kind == Step::Kind::incident) {
        const int from = p.clauses[static_cast<std::size_t>(s.from)].dim,
                  to = p.clauses[static_cast<std::size_t>(s.clause)].dim;
        relations_[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)] =
            whole_relation(from, to, starts);
      }
  }

  const Plan& plan() const { return plan_; }
  /// Candidates of the anchor clause, in increasing id order.
  std::vector<Index> anchors() const {
    std::vector<Index> out;
    const int anchor = plan_.steps[0].clause;
    const auto& m = masks_[static_cast<std::size_t>(anchor)];
    // When the next step looks near the anchor, an anchor with no cell in reach is no start.
    const Csr* reach =
        plan_.steps.size() > 1 && plan_.steps[1].kind == Step::Kind::near && plan_.steps[1].from == anchor
            ? &near_.at({anchor, plan_.steps[1].clause})
            : nullptr;
    for (std::size_t c = 0; c < m.size(); ++c)
      if (m[c] && (!reach || reach->row_size(c) > 0)) out.push_back(static_cast<Index>(c));
    return out;
  }

  /// All matches anchored at `cell`, appended to `out` (clause order).
  /// `bound` is scratch of one entry per clause, all -1 (and left so).
  void run(Index cell, std::vector<Index>& out, std::vector<Index>& bound) const {
    out_ = &out;
    const Step& first = plan_.steps[0];
    if (try_bind(bound, first.clause, cell)) {
      descend(bound, 1);
      bound[static_cast<std::size_t>(first.clause)] = -1;
    }
  }

 private:
  void compute_mask(std::size_t k) {
    const PatchClause& c = p_.clauses[k];
    const auto n = static_cast<std::size_t>(view_->count(c.dim));
    std::vector<std::uint8_t> m(n, c.never ? 0 : 1);
    for (const auto& [slot, type] : c.type_fields) {
      const Column& col = *b_.columns[static_cast<std::size_t>(slot)];
      if (col.all_present()) continue;
      for (std::size_t i = 0; i < n; ++i) m[i] = m[i] && col.present(i);
    }
    if (c.on_boundary) {
      std::vector<std::uint8_t> on(n, 0);
      for (CellId x : complex_.boundary(c.dim)) on[static_cast<std::size_t>(x)] = 1;
      for (std::size_t i = 0; i < n; ++i) m[i] = m[i] && on[i];
    }
    if (c.test) {
      std::vector<Index> ids(batch_rows);
      std::vector<const Index*> cols(p_.clauses.size(), nullptr);
      Evaluator ev(b_);
      for (std::size_t start = 0; start < n; start += batch_rows) {
        const std::size_t rows = std::min(batch_rows, n - start);
        for (std::size_t r = 0; r < rows; ++r) ids[r] = static_cast<Index>(start + r);
        cols[k] = ids.data();
        ev.reset(rows, cols);
        const Reg& v = ev.eval(c.test);
        for (std::size_t r = 0; r < rows; ++r) m[start + r] = m[start + r] && ev.ok[r] && v.i[r] != 0;
      }
    }
    counts_[k] = static_cast<std::size_t>(std::count(m.begin(), m.end(), 1));
    masks_[k] = std::move(m);
  }

  void make_plan() {
    const std::size_t K = p_.clauses.size();
    std::vector<std::uint8_t> bound(K, 0);
    const int anchor = choose_anchor();
    if (describe_) {
      std::ostringstream line;
      line << "anchor " << p_.clauses[static_cast<std::size_t>(anchor)].name << ": "
           << counts_[static_cast<std::size_t>(anchor)] << " candidate "
           << p_.clauses[static_cast<std::size_t>(anchor)].dim << "-cells";
      plan_.lines.push_back(line.str());
    }
    plan_.steps.push_back({Step::Kind::scan, anchor, -1, 0});
    bound[static_cast<std::size_t>(anchor)] = 1;
    // Lists are expanded lazily: a list step multiplies the partial matches by its
    // rotations and directions, a near step by the few cells within reach, so the
    // near steps go first and the lists bind on the fewer partial matches left.
    std::vector<int> pending{anchor};
    while (std::count(bound.begin(), bound.end(), 1) < static_cast<std::ptrdiff_t>(K)) {
      int rank = 4;
      Step best = best_relation_step(bound, pending, rank);
      if (rank > 0) {
        // A pending list binds its members together, before any of them one by one.
        auto it = std::find_if(pending.begin(), pending.end(), [&](int k) { return has_lists(k); });
        if (it != pending.end()) {
          const int k = *it;
          pending.erase(it);
          expand(k, bound, pending);
          continue;
        }
      }
      if (best.clause < 0) {
        for (std::size_t k = 0; k < K; ++k)
          if (!bound[k] && (best.clause < 0 || counts_[k] < counts_[static_cast<std::size_t>(best.clause)]))
            best.clause = static_cast<int>(k);
      }
      if (describe_) plan_.lines.push_back(describe_step(best));
      plan_.steps.push_back(best);
      bound[static_cast<std::size_t>(best.clause)] = 1;
      pending.push_back(best.clause);
    }
    // Lists of clauses bound last still check their cells.
    for (int k : pending)
      if (has_lists(k)) expand(k, bound, pending);
    if (describe_)
      plan_.lines.push_back(
          "checks: masks first (record type, test, boundary), then incidences and distances as soon as both "
          "ends are bound, the predicate last");
  }

  /// The anchor: fewest candidates per clause it binds (itself and the members of
  /// its lists, bound together from each candidate); among equals, the first. A
  /// plain count would let a few cells more or less (a volume removed: four more
  /// boundary faces than vertices on a sheet) swap the anchor for a clause that
  /// binds nothing else, and the search for a far slower one.
  int choose_anchor() const {
    auto per_bound = [&](std::size_t k) {
      return static_cast<double>(counts_[k]) / static_cast<double>(1 + p_.clauses[k].ordered.size());
    };
    int anchor = 0;
    for (std::size_t k = 1; k < p_.clauses.size(); ++k)
      if (per_bound(k) < per_bound(static_cast<std::size_t>(anchor))) anchor = static_cast<int>(k);
    return anchor;
  }

  /// The best step along a relation from a bound clause to an unbound one (a near
  /// step ranks 0, an incidence 2; `rank` stays 4 when there is none).
  Step best_relation_step(const std::vector<std::uint8_t>& bound, const std::vector<int>& pending,
                          int& rank) const {
    Step best{Step::Kind::scan, -1, -1, 0};
    for (const auto& r : p_.relations) {
      for (int side = 0; side < 2; ++side) {
        const int from = side ? r.lower : r.upper, to = side ? r.upper : r.lower;
        if (!bound[static_cast<std::size_t>(from)] || bound[static_cast<std::size_t>(to)]) continue;
        // A clause a pending list will bind is bound by it; the relation then checks it.
        if (listed_by_pending(to, pending)) continue;
        const int my = r.kind == PatchRelation::Kind::near ? 0 : 2;
        if (my < rank) {
          rank = my;
          best = {my == 2 ? Step::Kind::incident : Step::Kind::near, to, from, r.radius};
        }
      }
    }
    return best;
  }

  std::string describe_step(const Step& step) const {
    const auto& c = p_.clauses[static_cast<std::size_t>(step.clause)];
    std::ostringstream l;
    switch (step.kind) {
      case Step::Kind::incident:
        l << c.name << ": the " << c.dim << "-cells incident to "
          << p_.clauses[static_cast<std::size_t>(step.from)].name << " (the view's rows)";
        break;
      case Step::Kind::near:
        l << c.name << ": the " << c.dim << "-cells within " << step.radius << " of "
          << p_.clauses[static_cast<std::size_t>(step.from)].name << " (a grid of buckets)";
        break;
      default:
        l << c.name << ": every " << c.dim << "-cell passing its constraints ("
          << counts_[static_cast<std::size_t>(step.clause)] << ")";
        break;
    }
    return l.str();
  }

  bool listed_by_pending(int clause, const std::vector<int>& pending) const {
    for (int k : pending) {
      const auto& c = p_.clauses[static_cast<std::size_t>(k)];
      for (const auto* list : {&c.ordered, &c.ordered2, &c.faces_set, &c.cofaces_set})
        if (std::find(list->begin(), list->end(), clause) != list->end()) return true;
    }
    return false;
  }

  bool has_lists(int k) const {
    const auto& c = p_.clauses[static_cast<std::size_t>(k)];
    return !c.ordered.empty() || !c.faces_set.empty() || !c.cofaces_set.empty();
  }

  /// The steps of a bound clause's lists; the clauses they bind become pending.
  void expand(int k, std::vector<std::uint8_t>& bound, std::vector<int>& pending) {
    const auto& c = p_.clauses[static_cast<std::size_t>(k)];
    if (!c.ordered.empty()) {
      plan_.steps.push_back({Step::Kind::lists, k, -1, 0});
      if (describe_)
        plan_.lines.push_back("the lists of " + c.name + ": every rotation and direction around it");
      for (const auto* list : {&c.ordered, &c.ordered2})
        for (int j : *list)
          if (!bound[static_cast<std::size_t>(j)]) {
            bound[static_cast<std::size_t>(j)] = 1;
            pending.push_back(j);
          }
    }
    if (!c.faces_set.empty() || !c.cofaces_set.empty()) {
      plan_.steps.push_back({Step::Kind::sets, k, -1, 0});
      if (describe_) plan_.lines.push_back("the listed faces/cofaces of " + c.name + ": every assignment");
      for (const auto* list : {&c.faces_set, &c.cofaces_set})
        for (int j : *list)
          if (!bound[static_cast<std::size_t>(j)]) {
            bound[static_cast<std::size_t>(j)] = 1;
            pending.push_back(j);
          }
    }
  }

  /// The view's incident(from, to) when the search reads many of its rows (`starts`
  /// anchors, each reading one row or more), else null: the rows are then read one by one.
  const Csr* whole_relation(int from, int to, std::size_t starts) const {
    return reads_most(starts, static_cast<std::size_t>(view_->count(from))) ? &view_->incident(from, to)
                                                                            : nullptr;
  }

  /// Row `cell` of incident(from, to), sorted: from the whole relation, or read from
  /// the view's blocks into `buffer`.
  std::span<const Index> relation_row(int from, int to, Index cell, std::vector<Index>& buffer) const {
    if (const Csr* whole = relations_[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)])
      return whole->row(static_cast<std::size_t>(cell));
    thread_local std::vector<Index> scratch;
    topocoll::detail::incident_row(*view_, from, to, static_cast<std::size_t>(cell), buffer, scratch);
    return buffer;
  }

  bool incident(int lower_dim, Index lower, int upper_dim, Index upper) const {
    thread_local std::vector<Index> buffer;
    const auto row = relation_row(upper_dim, lower_dim, upper, buffer);
    return std::binary_search(row.begin(), row.end(), lower);
  }

  double distance(int da, Index a, int db, Index b) const {
    const auto& pa = centroid_[static_cast<std::size_t>(da)][static_cast<std::size_t>(a)];
    const auto& pb = centroid_[static_cast<std::size_t>(db)][static_cast<std::size_t>(b)];
    return std::sqrt((pa[0] - pb[0]) * (pa[0] - pb[0]) + (pa[1] - pb[1]) * (pa[1] - pb[1]) +
                     (pa[2] - pb[2]) * (pa[2] - pb[2]));
  }

  /// Binds clause k to cell c if its mask, distinctness and relations allow.
  bool try_bind(std::vector<Index>& bound, int k, Index c) const {
    if (bound[static_cast<std::size_t>(k)] >= 0) return bound[static_cast<std::size_t>(k)] == c;
    if (!masks_[static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]) return false;
    for (int j : rivals_[static_cast<std::size_t>(k)])
      if (bound[static_cast<std::size_t>(j)] == c) return false;  // distinct cells
    bound[static_cast<std::size_t>(k)] = c;
    for (int ri : relations_of_[static_cast<std::size_t>(k)]) {
      const auto& r = p_.relations[static_cast<std::size_t>(ri)];
      const int other = r.lower == k ? r.upper : r.lower;
      if (bound[static_cast<std::size_t>(other)] < 0) continue;
      const auto& lo = p_.clauses[static_cast<std::size_t>(r.lower)];
      const auto& up = p_.clauses[static_cast<std::size_t>(r.upper)];
      const bool ok = r.kind == PatchRelation::Kind::incident
                          ? incident(lo.dim, bound[static_cast<std::size_t>(r.lower)], up.dim,
                                     bound[static_cast<std::size_t>(r.upper)])
                          : distance(lo.dim, bound[static_cast<std::size_t>(r.lower)], up.dim,
                                     bound[static_cast<std::size_t>(r.upper)]) <= r.radius;
      if (!ok) {
        bound[static_cast<std::size_t>(k)] = -1;
        return false;
      }
    }
    return true;
  }

  /// Binds several clauses at once; undoes them all if one fails.
  bool bind_all(std::vector<Index>& bound, const std::vector<std::pair<int, Index>>& pairs,
                std::vector<int>& made) const {
    for (auto [k, c] : pairs) {
      const bool was = bound[static_cast<std::size_t>(k)] >= 0;
      if (!try_bind(bound, k, c)) {
        for (int j : made) bound[static_cast<std::size_t>(j)] = -1;
        made.clear();
        return false;
      }
      if (!was) made.push_back(k);
    }
    return true;
  }

  void descend(std::vector<Index>& bound, std::size_t s) const {
    if (s == plan_.steps.size()) {
      out_->insert(out_->end(), bound.begin(), bound.end());
      return;
    }
    const Step& step = plan_.steps[s];
    const auto& c = p_.clauses[static_cast<std::size_t>(step.clause)];
    auto each = [&](Index cell) {
      if (!try_bind(bound, step.clause, cell)) return;
      descend(bound, s + 1);
      bound[static_cast<std::size_t>(step.clause)] = -1;
    };
    switch (step.kind) {
      case Step::Kind::scan: {
        const auto& m = masks_[static_cast<std::size_t>(step.clause)];
        for (std::size_t x = 0; x < m.size(); ++x)
          if (m[x]) each(static_cast<Index>(x));
        return;
      }
      case Step::Kind::incident: {
        const auto& from = p_.clauses[static_cast<std::size_t>(step.from)];
        // The row stays put while deeper steps bind: the whole relation is the view's,
        // which outlives the search, and a row read from the blocks has this buffer.
        std::vector<Index> buffer;
        for (Index x : relation_row(from.dim, c.dim, bound[static_cast<std::size_t>(step.from)], buffer))
          each(x);
        return;
      }
      case Step::Kind::near: {
        for (Index x : near_.at({step.from, step.clause})
                           .row(static_cast<std::size_t>(bound[static_cast<std::size_t>(step.from)])))
          each(x);
        return;
      }
      case Step::Kind::lists:
        lists(bound, s, step.clause);
        return;
      case Step::Kind::sets:
        sets(bound, s, step.clause);
        return;
    }
  }

  /// Every rotation and direction of a bound clause's cyclic lists.
  void lists(std::vector<Index>& bound, std::size_t s, int k) const {
    const auto& c = p_.clauses[static_cast<std::size_t>(k)];
    const Index cell = bound[static_cast<std::size_t>(k)];
    std::vector<Index> vs, es;
    if (c.dim == 1) {
      const auto row = view_->faces_of(1, static_cast<std::size_t>(cell));
      vs.assign(row.begin(), row.end());
    } else {
      const auto lv = view_->loop_of(static_cast<std::size_t>(cell));
      const auto le = view_->faces_of(2, static_cast<std::size_t>(cell));
      vs.assign(lv.begin(), lv.end());
      es.assign(le.begin(), le.end());
    }
    const std::size_t n = vs.size();
    if (c.ordered.size() != n) return;  // a list binds cells of exactly that size
    const bool vertices = c.ordered_dim == 0;
    // Allocated once per call, not per rotation: this loop is a patch's inner loop.
    std::vector<std::pair<int, Index>> pairs;
    pairs.reserve(2 * n);
    std::vector<int> made;
    made.reserve(2 * n);
    for (int dir : {1, -1}) {
      if (n == 2 && dir < 0 && c.dim == 2) continue;
      for (std::size_t r = 0; r < n; ++r) {
        pairs.clear();
        made.clear();
        for (std::size_t i = 0; i < n; ++i) {
          // Positions around the loop, wrapped by one add or subtract (a division per
          // index was half of a patch's matching time).
          const auto N = static_cast<long>(n), R = static_cast<long>(r), I = static_cast<long>(i);
          const auto wrap = [N](long x) {
            return static_cast<std::size_t>(x < 0 ? x + N : x >= N ? x - N : x);
          };
          const std::size_t vi = wrap(R + dir * I);
          const std::size_t ei = dir > 0 ? vi : wrap(R - 1 - I);
          if (vertices) {
            pairs.emplace_back(c.ordered[i], vs[vi]);
            if (!c.ordered2.empty()) pairs.emplace_back(c.ordered2[i], es[ei]);
          } else {
            pairs.emplace_back(c.ordered[i], es[ei]);
          }
        }
        if (!bind_all(bound, pairs, made)) continue;
        descend(bound, s + 1);
        for (int j : made) bound[static_cast<std::size_t>(j)] = -1;
      }
      if (c.dim == 1) break;  // an edge: both orders come from r = 0, 1
    }
  }

  /// Every injective assignment of a bound clause's listed faces/cofaces.
  void sets(std::vector<Index>& bound, std::size_t s, int k) const {
    const auto& c = p_.clauses[static_cast<std::size_t>(k)];
    const Index cell = bound[static_cast<std::size_t>(k)];
    std::vector<std::pair<int, std::vector<Index>>> slots;  // clause, candidates
    if (!c.faces_set.empty()) {
      const auto row = view_->faces_of(c.dim, static_cast<std::size_t>(cell));
      for (int j : c.faces_set) slots.push_back({j, {row.begin(), row.end()}});
    }
    if (!c.cofaces_set.empty()) {
      const auto row = view_->cofaces_of(c.dim, static_cast<std::size_t>(cell));
      for (int j : c.cofaces_set) slots.push_back({j, {row.begin(), row.end()}});
    }
    std::function<void(std::size_t)> go = [&](std::size_t i) {
      if (i == slots.size()) {
        descend(bound, s + 1);
        return;
      }
      const int j = slots[i].first;
      if (bound[static_cast<std::size_t>(j)] >= 0) {
        const auto& cand = slots[i].second;
        if (std::find(cand.begin(), cand.end(), bound[static_cast<std::size_t>(j)]) != cand.end()) go(i + 1);
        return;
      }
      for (Index x : slots[i].second) {
        if (!try_bind(bound, j, x)) continue;
        go(i + 1);
        bound[static_cast<std::size_t>(j)] = -1;
      }
    };
    go(0);
  }

  const CompiledPatchData& p_;
  const Binding& b_;
  Complex& complex_;
  bool describe_;  // the plan's lines for explain(); formatting them costs more than a small match
  std::shared_ptr<const View> view_;
  std::vector<std::vector<std::uint8_t>> masks_;
  std::array<std::array<const Csr*, 4>, 4> relations_{};  // incident(from, to) read whole, else null
  std::vector<std::vector<int>> rivals_;        // per clause: the clauses it may not share a cell with
  std::vector<std::vector<int>> relations_of_;  // per clause: the relations it takes part in
  std::vector<std::size_t> counts_;
  std::array<std::vector<std::array<double, 3>>, 4> centroid_;
  Plan plan_;
  std::map<std::pair<int, int>, Csr> near_;  // (from clause, to clause) of the plan's near steps
  static thread_local std::vector<Index>* out_;
};

thread_local std::vector<Index>* Search::out_ = nullptr;

}  // namespace

namespace {

/// +1 if the loop of vertices runs from u to v, -1 if from v to u (0: not adjacent).
int direction(std::span<const Index> loop, Index u, Index v) {
  const std::size_t n = loop.size();
  for (std::size_t i = 0; i < n; ++i)
    if (loop[i] == u) {
      if (loop[(i + 1) % n] == v) return 1;
      if (loop[(i + n - 1) % n] == v) return -1;
    }
  return 0;
}

/// The matches whose merges the map can make as listed. Sewing glues two boundary
/// (D-1)-cells turning opposite ways, as their D-cells see them (a 2D component can be
/// turned over first); a pairing whose lists turn the same way would glue them with a
/// twist (two sheets that went through each other), which an orientable map cannot
/// hold: such matches are dropped, so that a predicate that accepts the geometry does
/// not make the sewing pair other vertices than it checked.
PatchMatches realizable_merges(const CompiledPatchData& p, Complex& complex, PatchMatches all) {
  std::vector<const CompiledOp*> merges;
  for (const auto& op : p.ops)
    if (op.kind == PatchOp::Kind::merge) merges.push_back(&op);
  if (merges.empty() || all.size() == 0) return all;
  const auto view = complex.view();
  const int D = p.dimension;
  std::optional<Components> parts;  // 2D: separate pieces may be turned over
  PatchMatches kept;
  kept.clauses = all.clauses;
  for (std::size_t m = 0; m < all.size(); ++m) {
    const auto cells = all.match(m);
    bool ok = true;
    for (const CompiledOp* op : merges) {
      int dir[2] = {0, 0};
      Index piece[2] = {0, 0};
      for (int side = 0; side < 2; ++side) {
        const auto& clause =
            p.clauses[static_cast<std::size_t>(op->operands[static_cast<std::size_t>(side)])];
        const Index cell = cells[static_cast<std::size_t>(op->operands[static_cast<std::size_t>(side)])];
        const Index u = cells[static_cast<std::size_t>(clause.ordered[0])],
                    v = cells[static_cast<std::size_t>(clause.ordered[1])];
        if (D == 3) {
          dir[side] = direction(view->loop_of(static_cast<std::size_t>(cell)), u, v);
        } else {
          // An edge's direction in the loop of its one 2-cell.
          const auto cof = view->cofaces_of(1, static_cast<std::size_t>(cell));
          if (cof.size() != 1) continue;
          dir[side] = direction(view->loop_of(static_cast<std::size_t>(cof[0])), u, v);
          piece[side] = u;
        }
      }
      if (dir[0] == 0 || dir[1] == 0 || dir[0] != dir[1]) continue;
      if (D == 2) {
        if (!parts) parts = complex.components();
        if (parts->vertex_label[static_cast<std::size_t>(piece[0])] !=
            parts->vertex_label[static_cast<std::size_t>(piece[1])])
          continue;
      }
      ok = false;
    }
    if (ok) kept.cells.insert(kept.cells.end(), cells.begin(), cells.end());
  }
  return kept;
}

}  // namespace

PatchMatches match_patch(const CompiledPatchData& p, const Binding& b, Complex& complex, int threads,
                         std::vector<std::string>* plan) {
  const Search search(p, b, complex, plan != nullptr);
  if (plan) *plan = search.plan().lines;
  const std::vector<Index> anchors = search.anchors();
  const auto K = static_cast<int>(p.clauses.size());
  if (p.predicate_function) threads = 1;  // user code: not assumed thread-safe
  std::vector<std::vector<Index>> found(topocoll::detail::chunks(anchors.size(), threads));
  topocoll::detail::parallel_chunks(anchors.size(), threads,
                                    [&](std::size_t chunk, std::size_t lo, std::size_t hi) {
                                      std::vector<Index> bound(p.clauses.size(), -1);
                                      for (std::size_t a = lo; a < hi; ++a)
                                        search.run(anchors[a], found[chunk], bound);
                                    });
  PatchMatches all;
  all.clauses = K;
  for (auto& f : found) all.cells.insert(all.cells.end(), f.begin(), f.end());
  // The predicate, column-wise over the matches.
  if (p.predicate && all.size() > 0) {
    std::vector<std::uint8_t> keep(all.size(), 1);
    std::vector<std::vector<Index>> cols(static_cast<std::size_t>(K));
    Evaluator ev(b);
    for (std::size_t start = 0; start < all.size(); start += batch_rows) {
      const std::size_t rows = std::min(batch_rows, all.size() - start);
      std::vector<const Index*> ptrs(static_cast<std::size_t>(K));
      for (int k = 0; k < K; ++k) {
        cols[static_cast<std::size_t>(k)].resize(rows);
        for (std::size_t r = 0; r < rows; ++r)
          cols[static_cast<std::size_t>(k)][r] =
              all.cells[(start + r) * static_cast<std::size_t>(K) + static_cast<std::size_t>(k)];
        ptrs[static_cast<std::size_t>(k)] = cols[static_cast<std::size_t>(k)].data();
      }
      ev.reset(rows, ptrs);
      const Reg& v = ev.eval(p.predicate);
      for (std::size_t r = 0; r < rows; ++r) keep[start + r] = ev.ok[r] && v.i[r] != 0;
    }
    PatchMatches kept;
    kept.clauses = K;
    for (std::size_t m = 0; m < all.size(); ++m)
      if (keep[m]) kept.cells.insert(kept.cells.end(), all.match(m).begin(), all.match(m).end());
    all = std::move(kept);
  }
  all = realizable_merges(p, complex, std::move(all));
  if (p.predicate_function) {
    PatchMatches kept;
    kept.clauses = K;
    for (std::size_t m = 0; m < all.size(); ++m) {
      const auto cells = all.match(m);
      std::vector<CellId> ids(cells.begin(), cells.end());
      if (p.predicate_function(complex, ids)) kept.cells.insert(kept.cells.end(), cells.begin(), cells.end());
    }
    all = std::move(kept);
  }
  return all;
}

}  // namespace topocoll::rewrite::detail
