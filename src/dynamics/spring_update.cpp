// update_springs: the springs of the vertices around the cells that changed since
// the view a network follows, rebuilt in their blocks; every other row kept.
#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "dynamics/spring_rows.hpp"
#include "topocoll/dynamics/springs.hpp"

namespace topocoll {

using detail::Block;
using detail::block_bits;
using detail::block_vertices;
using detail::diagonal_springs_of;
using detail::in_row_order;
using detail::RestLengths;
using detail::rows_in_block;
using detail::side_spring;
using detail::Spring;

namespace {

/// A block's owned springs with the rows `rows` names (sorted, local) replaced by
/// `contents`; `count` rows in all, the other rows copied. Returns the copied rows
/// whose springs moved to other slots (the incoming rows naming them must follow).
std::vector<std::size_t> rebuild_owned(Block& B, std::size_t count, const std::vector<std::size_t>& rows,
                                       const std::vector<std::vector<Spring>>& contents, bool per_start,
                                       bool per_end) {
  std::vector<std::size_t> shifted;
  Block out;
  out.begin.reserve(count + 1);
  out.begin.push_back(0);
  out.other.reserve(B.other.size() + 16);
  out.source.reserve(B.source.size() + 16);
  const std::size_t old_rows = B.begin.empty() ? 0 : B.begin.size() - 1;
  std::size_t next = 0, r = 0;
  while (r < count) {
    if (next < rows.size() && rows[next] == r) {
      for (const Spring& sp : contents[next]) {
        out.other.push_back(sp.b);
        out.source.push_back(sp.source);
        if (per_start) out.start_of.push_back(sp.start);
        if (per_end) out.end_of.push_back(sp.end);
      }
      out.begin.push_back(static_cast<std::uint32_t>(out.other.size()));
      ++next, ++r;
      continue;
    }
    if (r >= old_rows) {  // a new row with no springs given: empty
      out.begin.push_back(static_cast<std::uint32_t>(out.other.size()));
      ++r;
      continue;
    }
    // A run of kept rows up to the next replaced one: one copy per array, the
    // row starts shifted.
    const std::size_t stop = std::min({count, old_rows, next < rows.size() ? rows[next] : count});
    const std::uint32_t s0 = B.begin[r], s1 = B.begin[stop];
    const auto shift = static_cast<std::int64_t>(out.other.size()) - s0;
    for (std::size_t q = r; q < stop; ++q) {
      if (shift != 0 && B.begin[q + 1] > B.begin[q]) shifted.push_back(q);
      out.begin.push_back(static_cast<std::uint32_t>(B.begin[q + 1] + shift));
    }
    out.other.insert(out.other.end(), B.other.begin() + s0, B.other.begin() + s1);
    out.source.insert(out.source.end(), B.source.begin() + s0, B.source.begin() + s1);
    if (per_start) out.start_of.insert(out.start_of.end(), B.start_of.begin() + s0, B.start_of.begin() + s1);
    if (per_end) out.end_of.insert(out.end_of.end(), B.end_of.begin() + s0, B.end_of.begin() + s1);
    r = stop;
  }
  B.begin = std::move(out.begin);
  B.other = std::move(out.other);
  B.source = std::move(out.source);
  B.start_of = std::move(out.start_of);
  B.end_of = std::move(out.end_of);
  B.force.clear();
  B.force32.clear();
  return shifted;
}

/// The same for the springs the block's vertices are the higher end of.
void rebuild_incoming(Block& B, std::size_t count, const std::vector<std::size_t>& rows,
                      const std::vector<std::vector<std::pair<Index, std::uint32_t>>>& contents) {
  std::vector<std::uint32_t> in_begin{0};
  std::vector<Index> owner;
  std::vector<std::uint32_t> slot;
  in_begin.reserve(count + 1);
  owner.reserve(B.in_owner.size() + 16);
  slot.reserve(B.in_slot.size() + 16);
  const std::size_t old_rows = B.in_begin.empty() ? 0 : B.in_begin.size() - 1;
  std::size_t next = 0, r = 0;
  while (r < count) {
    if (next < rows.size() && rows[next] == r) {
      for (auto [u, k] : contents[next]) {
        owner.push_back(u);
        slot.push_back(k);
      }
      in_begin.push_back(static_cast<std::uint32_t>(owner.size()));
      ++next, ++r;
      continue;
    }
    if (r >= old_rows) {
      in_begin.push_back(static_cast<std::uint32_t>(owner.size()));
      ++r;
      continue;
    }
    const std::size_t stop = std::min({count, old_rows, next < rows.size() ? rows[next] : count});
    const std::uint32_t q0 = B.in_begin[r], q1 = B.in_begin[stop];
    const auto shift = static_cast<std::int64_t>(owner.size()) - q0;
    for (std::size_t q = r; q < stop; ++q)
      in_begin.push_back(static_cast<std::uint32_t>(B.in_begin[q + 1] + shift));
    owner.insert(owner.end(), B.in_owner.begin() + q0, B.in_owner.begin() + q1);
    slot.insert(slot.end(), B.in_slot.begin() + q0, B.in_slot.begin() + q1);
    r = stop;
  }
  B.in_begin = std::move(in_begin);
  B.in_owner = std::move(owner);
  B.in_slot = std::move(slot);
}

/// What changed between the view the springs follow and the current one, as the
/// vertices (current ids) whose springs must be rebuilt.
class ChangedVertices {
 public:
  ChangedVertices(const View& before, const View& now, const SpringNetwork& net, const RestLengths& rest,
                  bool diagonals)
      : before_(before), now_(now) {
    find_edges(net, rest);
    if (diagonals) find_faces();
    for (CellId v = std::min(before.count(0), now.count(0)); v < now.count(0); ++v)
      vertices_.push_back(static_cast<Index>(v));  // created: rows to add
    std::sort(vertices_.begin(), vertices_.end());
    vertices_.erase(std::unique(vertices_.begin(), vertices_.end()), vertices_.end());
    // Ids the edit freed name no vertex now.
    vertices_.erase(std::lower_bound(vertices_.begin(), vertices_.end(), static_cast<Index>(now.count(0))),
                    vertices_.end());
  }
  /// Sorted, distinct, current ids.
  const std::vector<Index>& vertices() const { return vertices_; }

 private:
  void mark_row(std::span<const Index> row) { vertices_.insert(vertices_.end(), row.begin(), row.end()); }
  /// An edge changed when its ends did, or, its ends equal, its rest lengths (an
  /// edge moved onto the id of one with the same ends).
  void find_edges(const SpringNetwork& net, const RestLengths& rest) {
    const auto old_edges = static_cast<std::size_t>(before_.count(1));
    const auto edges = static_cast<std::size_t>(now_.count(1));
    now_.for_each_unshared_face_row(1, before_, [&](std::size_t e, bool same) {
      if (same && (!rest.from_fields() || same_rest(net, e, rest))) return;
      if (e < old_edges) mark_row(before_.faces_of(1, e));
      if (e < edges) {
        mark_row(now_.faces_of(1, e));
        changed_edges_.push_back(e);
      }
    });
  }
  /// Whether the side spring of edge e (whose ends did not change) rests as the fields say.
  bool same_rest(const SpringNetwork& net, std::size_t e, const RestLengths& rest) const {
    const auto ends = now_.faces_of(1, e);
    const Index a = std::min(ends[0], ends[1]), b = std::max(ends[0], ends[1]);
    const SpringNetwork::Class& sides = net.classes[0];
    const Block& B = sides.block_of(a);
    const std::size_t r = static_cast<std::size_t>(a) & (block_vertices - 1);
    for (std::uint32_t s = B.begin[r]; s < B.begin[r + 1]; ++s)
      if (B.other[s] == b && B.source[s] == static_cast<Index>(e))
        return (sides.uniform_start ? sides.start : B.start_of[s]) == rest.start(e) &&
               (sides.uniform_end ? sides.end : B.end_of[s]) == rest.end(e);
    return false;  // a loop edge: no spring to compare, its quads are revisited
  }
  /// A 2-cell changed when its loop or its edges did, or an edge's rest lengths.
  void find_faces() {
    const auto old_faces = static_cast<std::size_t>(before_.count(2));
    const auto faces = static_cast<std::size_t>(now_.count(2));
    auto changed = [&](std::size_t f, bool same) {
      if (same) return;
      if (f < old_faces && before_.loop_of(f).size() == 4) mark_row(before_.loop_of(f));
      if (f < faces && now_.loop_of(f).size() == 4) mark_row(now_.loop_of(f));
    };
    now_.for_each_unshared_loop(before_, changed);
    now_.for_each_unshared_face_row(2, before_, changed);
    for (std::size_t e : changed_edges_)
      for (Index f : now_.cofaces_of(1, e))
        if (now_.loop_of(static_cast<std::size_t>(f)).size() == 4)
          mark_row(now_.loop_of(static_cast<std::size_t>(f)));
  }

  const View& before_;
  const View& now_;
  std::vector<Index> vertices_;
  std::vector<std::size_t> changed_edges_;
};

/// The springs at vertex v in the current view, oriented: sides (from the edges
/// at v) and diagonals (of the quads at v), each list by (owner, other, source).
struct VertexSprings {
  std::array<std::vector<Spring>, 2> classes;
};

VertexSprings springs_at(const View& view, Index v, const RestLengths& rest, bool diagonals) {
  VertexSprings out;
  const auto edges = view.cofaces_of(0, static_cast<std::size_t>(v));
  for (Index e : edges) {
    const auto ends = view.faces_of(1, static_cast<std::size_t>(e));
    if (auto sp = side_spring(ends[0], ends[1], static_cast<std::size_t>(e), rest))
      out.classes[0].push_back(*sp);
  }
  if (diagonals) {
    std::vector<Index> faces;
    for (Index e : edges) {
      const auto around = view.cofaces_of(1, static_cast<std::size_t>(e));
      faces.insert(faces.end(), around.begin(), around.end());
    }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    for (Index f : faces) {
      const auto x = static_cast<std::size_t>(f);
      diagonal_springs_of(view.loop_of(x), view.faces_of(2, x), x, rest, [&](const Spring& sp) {
        if (sp.a == v || sp.b == v) out.classes[1].push_back(sp);
      });
    }
  }
  for (auto& list : out.classes) std::stable_sort(list.begin(), list.end(), in_row_order);
  return out;
}

/// Stores the rest lengths per spring from now on: a new spring rests elsewhere
/// than the class's uniform value.
void rest_per_spring(SpringNetwork::Class& cls, bool start) {
  for (Block& B : cls.blocks)
    (start ? B.start_of : B.end_of).assign(B.springs(), start ? cls.start : cls.end);
  (start ? cls.uniform_start : cls.uniform_end) = false;
}

void keep_uniformity(SpringNetwork::Class& cls, const std::vector<VertexSprings>& rows, std::size_t c) {
  bool first = cls.springs == 0;  // an empty class takes the first value it gets
  for (const VertexSprings& vs : rows)
    for (const Spring& sp : vs.classes[c]) {
      if (first) {
        cls.start = sp.start;
        cls.end = sp.end;
        first = false;
      }
      if (cls.uniform_start && sp.start != cls.start) rest_per_spring(cls, true);
      if (cls.uniform_end && sp.end != cls.end) rest_per_spring(cls, false);
    }
}

/// The rows of `vertices` (sorted) grouped by block: calls rebuild(block, local rows, positions in
/// `vertices`).
template <class Rebuild>
void by_block(const std::vector<Index>& vertices, Rebuild&& rebuild) {
  std::size_t i = 0;
  std::vector<std::size_t> rows, at;
  while (i < vertices.size()) {
    const std::size_t b = static_cast<std::size_t>(vertices[i]) >> block_bits;
    rows.clear();
    at.clear();
    for (; i < vertices.size() && (static_cast<std::size_t>(vertices[i]) >> block_bits) == b; ++i) {
      rows.push_back(static_cast<std::size_t>(vertices[i]) & (block_vertices - 1));
      at.push_back(i);
    }
    rebuild(b, rows, at);
  }
}

/// The slot, in owner u's block, of each spring (u, w, source) of `incoming` (sorted).
std::vector<std::pair<Index, std::uint32_t>> incoming_refs(const SpringNetwork::Class& cls, Index w,
                                                           const std::vector<Spring>& incoming) {
  std::vector<std::pair<Index, std::uint32_t>> out;
  std::uint32_t from = 0;
  for (std::size_t k = 0; k < incoming.size(); ++k) {
    const Spring& sp = incoming[k];
    const Block& U = cls.block_of(sp.a);
    const std::size_t r = static_cast<std::size_t>(sp.a) & (block_vertices - 1);
    // Equal springs (one source, same ends) take successive positions.
    const bool repeat = k > 0 && incoming[k - 1].a == sp.a && incoming[k - 1].source == sp.source;
    std::uint32_t s = repeat ? from + 1 : U.begin[r];
    while (s < U.begin[r + 1] && !(U.other[s] == w && U.source[s] == sp.source)) ++s;
    if (s == U.begin[r + 1])
      throw std::logic_error("update_springs: a spring of vertex " + std::to_string(w) +
                             " is missing from its owner's row");
    from = s;
    out.emplace_back(sp.a, s);
  }
  return out;
}

/// The rows of one class replaced in place for the vertices an update revisits.
class ClassUpdate {
 public:
  ClassUpdate(SpringNetwork::Class& cls, std::size_t c, std::size_t vertices)
      : cls_(cls),
        c_(c),
        n_(vertices),
        blocks_((vertices + block_vertices - 1) / block_vertices),
        rebuilt_(blocks_, 0) {
    cls_.blocks.resize(blocks_);
  }
  ~ClassUpdate() {
    cls_.springs = 0;
    for (const Block& B : cls_.blocks) cls_.springs += static_cast<std::int64_t>(B.springs());
  }

  /// The owned rows of `vertices` (sorted) from their springs `at`. Returns the
  /// higher ends of the springs that moved to other slots in rows kept as they were.
  std::vector<Index> replace_owned(const std::vector<Index>& vertices, const std::vector<VertexSprings>& at) {
    std::vector<Index> moved_to;
    auto rebuild = [&](std::size_t b, const std::vector<std::size_t>& rows,
                       const std::vector<std::vector<Spring>>& contents) {
      Block& B = cls_.blocks[b];
      for (std::size_t r :
           rebuild_owned(B, rows_in_block(b, n_), rows, contents, !cls_.uniform_start, !cls_.uniform_end))
        moved_to.insert(moved_to.end(), B.other.begin() + B.begin[r], B.other.begin() + B.begin[r + 1]);
      rebuilt_[b] = 1;
    };
    by_block(vertices,
             [&](std::size_t b, const std::vector<std::size_t>& rows, const std::vector<std::size_t>& pos) {
               std::vector<std::vector<Spring>> contents(rows.size());
               for (std::size_t k = 0; k < rows.size(); ++k)
                 for (const Spring& sp : at[pos[k]].classes[c_])
                   if (sp.a == vertices[pos[k]]) contents[k].push_back(sp);
               rebuild(b, rows, contents);
             });
    // The last block lost rows (freed ids) with no revisited vertex left in it.
    if (blocks_ > 0 && cls_.blocks[blocks_ - 1].begin.size() != rows_in_block(blocks_ - 1, n_) + 1)
      rebuild(blocks_ - 1, {}, {});
    std::sort(moved_to.begin(), moved_to.end());
    moved_to.erase(std::unique(moved_to.begin(), moved_to.end()), moved_to.end());
    return moved_to;
  }

  /// The incoming rows of `vertices` (sorted) from their springs `at`, each spring
  /// found in its owner's (already replaced) row.
  void replace_incoming(const std::vector<Index>& vertices, const std::vector<VertexSprings>& at) {
    by_block(vertices,
             [&](std::size_t b, const std::vector<std::size_t>& rows, const std::vector<std::size_t>& pos) {
               std::vector<std::vector<std::pair<Index, std::uint32_t>>> contents(rows.size());
               for (std::size_t k = 0; k < rows.size(); ++k) {
                 std::vector<Spring> incoming;
                 for (const Spring& sp : at[pos[k]].classes[c_])
                   if (sp.b == vertices[pos[k]]) incoming.push_back(sp);
                 contents[k] = incoming_refs(cls_, vertices[pos[k]], incoming);
               }
               rebuild_incoming(cls_.blocks[b], rows_in_block(b, n_), rows, contents);
               rebuilt_[b] = 1;
             });
    if (blocks_ > 0 && cls_.blocks[blocks_ - 1].in_begin.size() != rows_in_block(blocks_ - 1, n_) + 1) {
      rebuild_incoming(cls_.blocks[blocks_ - 1], rows_in_block(blocks_ - 1, n_), {}, {});
      rebuilt_[blocks_ - 1] = 1;
    }
  }

  /// The incoming rows of `moved_to` (sorted; those of `replaced` are done) name
  /// springs whose slots moved: each entry takes the slot of the matching spring, the
  /// k-th entry of an owner the k-th spring of that owner's row ending here (both by source).
  void follow_slots(const std::vector<Index>& moved_to, const std::vector<Index>& replaced) {
    std::vector<Index> rest;
    std::set_difference(moved_to.begin(), moved_to.end(), replaced.begin(), replaced.end(),
                        std::back_inserter(rest));
    for (Index w : rest) {
      if (static_cast<std::size_t>(w) >= n_) continue;
      Block& B = cls_.blocks[static_cast<std::size_t>(w) >> block_bits];
      const std::size_t r = static_cast<std::size_t>(w) & (block_vertices - 1);
      Index last = -1;
      std::uint32_t s = 0;
      for (std::uint32_t q = B.in_begin[r]; q < B.in_begin[r + 1]; ++q) {
        const Index u = B.in_owner[q];
        const Block& U = cls_.block_of(u);
        const std::size_t ur = static_cast<std::size_t>(u) & (block_vertices - 1);
        s = u == last ? s + 1 : U.begin[ur];
        while (s < U.begin[ur + 1] && U.other[s] != w) ++s;
        if (s == U.begin[ur + 1])
          throw std::logic_error("update_springs: a spring of vertex " + std::to_string(w) +
                                 " is missing from its owner's row");
        B.in_slot[q] = s;
        last = u;
      }
      rebuilt_[static_cast<std::size_t>(w) >> block_bits] = 1;
    }
  }

  std::int64_t blocks_rebuilt() const { return std::count(rebuilt_.begin(), rebuilt_.end(), 1); }

 private:
  SpringNetwork::Class& cls_;
  std::size_t c_, n_, blocks_;
  std::vector<std::uint8_t> rebuilt_;
};

}  // namespace

SpringUpdate update_springs(const Complex& complex, const SpringModel& model, SpringNetwork& net) {
  auto now = complex.view();
  if (net.view == now) return {};
  const auto n0 = static_cast<std::size_t>(now->count(0));
  auto recompile = [&] {
    net = compile_springs(complex, model);
    SpringUpdate u{true, static_cast<std::int64_t>(n0), 0};
    for (const auto& c : net.classes) u.blocks += static_cast<std::int64_t>(c.blocks.size());
    return u;
  };
  // Below two blocks a compile costs less than finding what changed.
  if (!net.view || net.view->dimension() != now->dimension() || n0 <= 2 * block_vertices) return recompile();
  model.validate();
  const RestLengths rest(complex, model);
  const bool diagonals = model.with_diagonals && now->dimension() >= 2;
  const ChangedVertices changed(*net.view, *now, net, rest, diagonals);
  const std::vector<Index>& D = changed.vertices();
  if (4 * D.size() > n0) return recompile();

  // Everything is read (and the rest lengths checked) before the network changes.
  std::vector<VertexSprings> at(D.size());
  for (std::size_t i = 0; i < D.size(); ++i) at[i] = springs_at(*now, D[i], rest, diagonals);
  // The vertices whose incoming rows name a rebuilt row: D and the higher ends of its springs.
  std::vector<Index> W = D;
  for (std::size_t i = 0; i < D.size(); ++i)
    for (const auto& list : at[i].classes)
      for (const Spring& sp : list)
        if (sp.a == D[i]) W.push_back(sp.b);
  std::sort(W.begin(), W.end());
  W.erase(std::unique(W.begin(), W.end()), W.end());
  std::vector<VertexSprings> at_w(W.size());
  for (std::size_t i = 0, j = 0; i < W.size(); ++i) {
    while (j < D.size() && D[j] < W[i]) ++j;
    at_w[i] = j < D.size() && D[j] == W[i] ? at[j] : springs_at(*now, W[i], rest, diagonals);
  }

  SpringUpdate update;
  update.vertices = static_cast<std::int64_t>(D.size());
  for (std::size_t c = 0; c < 2; ++c) {
    SpringNetwork::Class& cls = net.classes[c];
    keep_uniformity(cls, at, c);
    ClassUpdate u(cls, c, n0);
    const std::vector<Index> shifted = u.replace_owned(D, at);
    u.replace_incoming(W, at_w);
    u.follow_slots(shifted, W);
    update.blocks += u.blocks_rebuilt();
  }
  net.topology_version = now->topology_version();
  net.vertices = static_cast<Index>(n0);
  net.view = std::move(now);
  return update;
}

}  // namespace topocoll
