#include "complex/dart_plan.hpp"

#include <algorithm>
#include <array>
#include <functional>
#include <numeric>

#include "core/check.hpp"
#include "core/union_find.hpp"

namespace topocoll::detail {

namespace {

struct EdgeUse {
  Index edge;
  Index local;  // local dart index
};

}  // namespace

DartPlan::DartPlan(const IncidenceData& incidence) : in_(incidence), dim_(incidence.dimension) {
  TC_REQUIRE(dim_ == 2 || dim_ == 3, ValueError,
             "from_incidence: a combinatorial map backend holds dimension 2 or 3, not " << dim_);
  check_ranges();
  check_purity();
  orient();
  check_stars();
}

void DartPlan::check_ranges() const {
  TC_REQUIRE(in_.vertices >= 0 && in_.vertices < std::numeric_limits<Index>::max(), ValueError,
             "from_incidence: vertex count " << in_.vertices << " is out of range");
  for (int d = 1; d <= dim_; ++d) {
    const Csr& f = in_.faces[d];
    TC_REQUIRE(!f.offsets.empty() && f.offsets.front() == 0 &&
                   f.offsets.back() == static_cast<std::int64_t>(f.indices.size()),
               ValueError,
               "from_incidence: faces[" << d << "] is not a valid CSR (offsets do not frame the indices)");
    TC_REQUIRE(f.rows() < static_cast<std::size_t>(std::numeric_limits<Index>::max()), ValueError,
               "from_incidence: too many " << d << "-cells (" << f.rows() << ")");
    const std::int64_t lower = in_.count(d - 1);
    for (std::size_t c = 0; c < f.rows(); ++c) {
      TC_REQUIRE(f.offsets[c + 1] >= f.offsets[c], ValueError,
                 "from_incidence: faces[" << d << "] offsets decrease at " << d << "-cell " << c);
      for (Index x : f.row(c))
        TC_REQUIRE(x >= 0 && x < lower, IndexError,
                   "from_incidence: " << d << "-cell " << c << " lists " << d - 1 << "-cell " << x
                                      << ", out of range (there are " << lower << ")");
    }
  }
  for (std::size_t e = 0; e < in_.faces[1].rows(); ++e)
    TC_REQUIRE(in_.faces[1].row_size(e) == 2, ValueError,
               "from_incidence: edge " << e << " lists " << in_.faces[1].row_size(e) << " vertices, not 2");
  for (std::size_t f = 0; f < in_.faces[2].rows(); ++f)
    TC_REQUIRE(in_.faces[2].row_size(f) >= 1, ValueError, "from_incidence: 2-cell " << f << " has no edge");
  if (dim_ == 3)
    for (std::size_t c = 0; c < in_.faces[3].rows(); ++c)
      TC_REQUIRE(in_.faces[3].row_size(c) >= 1, ValueError,
                 "from_incidence: 3-cell " << c << " has no 2-cell");
}

void DartPlan::check_purity() const {
  // A map has no dart for a cell that lies on no top cell.
  for (int d = 0; d < dim_; ++d) {
    std::vector<std::uint8_t> used(static_cast<std::size_t>(in_.count(d)), 0);
    for (Index x : in_.faces[d + 1].indices) used[static_cast<std::size_t>(x)] = 1;
    for (std::size_t i = 0; i < used.size(); ++i)
      TC_REQUIRE(
          used[i], TopologyError,
          "from_incidence: " << d << "-cell " << i << " is on no " << d + 1
                             << "-cell; a combinatorial map holds only pure complexes (every cell on the "
                                "boundary of a "
                             << dim_ << "-cell)");
  }
}

void DartPlan::loop_vertices(Index f, std::vector<Index>& out) const {
  const auto edges = in_.faces[2].row(static_cast<std::size_t>(f));
  const auto ends = [&](Index e) { return in_.faces[1].row(static_cast<std::size_t>(e)); };
  const std::size_t k = edges.size();
  out.resize(k);
  auto e0 = ends(edges[0]);
  if (k == 1) {
    TC_REQUIRE(e0[0] == e0[1], TopologyError,
               "from_incidence: 2-cell " << f << " has one edge, " << edges[0] << ", which is not a loop");
    out[0] = e0[0];
    return;
  }
  auto has = [&](std::span<const Index> e, Index v) { return e[0] == v || e[1] == v; };
  auto e1 = ends(edges[1]);
  Index start;
  if (!has(e1, e0[0]))
    start = e0[0];
  else if (!has(e1, e0[1]))
    start = e0[1];
  else
    start = e0[0];  // e0 and e1 join the same two vertices (a 2-gon or a fold)
  Index at = start;
  for (std::size_t i = 0; i < k; ++i) {
    auto e = ends(edges[i]);
    TC_REQUIRE(has(e, at), TopologyError,
               "from_incidence: 2-cell " << f << " is not a cycle: edge " << edges[i] << " (position " << i
                                         << ") does not meet vertex " << at
                                         << "; list the edges of a 2-cell in cyclic order");
    out[i] = at;
    at = (e[0] == at) ? e[1] : e[0];
  }
  TC_REQUIRE(at == start, TopologyError,
             "from_incidence: 2-cell " << f << " is not closed: its loop ends at vertex " << at
                                       << " instead of " << start);
}

namespace {

const char* const not_orientable =
    "; a combinatorial map holds only orientable complexes (check the cell lists or the gluing)";

/// Orienting the top cells is solving parities: parity(s) xor parity(t) is the
/// relative flip of sides s and t, constrained by every edge two sides share.
class SideOrientation {
 public:
  SideOrientation(const DartPlan& plan, const IncidenceData& in, std::size_t sides)
      : in_(in), loops_(in.faces[2]), uf_(sides), starts_(loops_.nnz()) {
    // The start vertex of every loop position, once (this runs before any dart
    // exists, so the array does not add to the build's peak memory).
    std::vector<Index> sv;
    for (std::size_t f = 0; f < loops_.rows(); ++f) {
      plan.loop_vertices(static_cast<Index>(f), sv);
      std::copy(sv.begin(), sv.end(), starts_.begin() + loops_.offsets[f]);
    }
  }

  /// 2D: each edge bounds at most two 2-cells; those two must run it in opposite ways.
  void constrain_2_cells() {
    // The uses of each edge (2-cell, position in its loop) in one pass over the loops:
    // looking the positions up per edge would cost a 2-cell of k edges k^2.
    const auto n_edges = static_cast<std::size_t>(in_.count(1));
    std::vector<std::int64_t> count(n_edges, 0);
    std::vector<std::array<std::pair<Index, std::size_t>, 2>> use(n_edges);
    for (std::size_t f = 0; f < loops_.rows(); ++f) {
      auto row = loops_.row(f);
      for (std::size_t i = 0; i < row.size(); ++i) {
        const auto e = static_cast<std::size_t>(row[i]);
        if (count[e] < 2) use[e][static_cast<std::size_t>(count[e])] = {static_cast<Index>(f), i};
        ++count[e];
      }
    }
    for (std::size_t e = 0; e < n_edges; ++e) {
      TC_REQUIRE(count[e] <= 2, TopologyError,
                 "from_incidence: edge " << e << " bounds " << count[e]
                                         << " 2-cells; a 2-map holds at most two per edge (non-manifold)");
      if (count[e] < 2) continue;
      const auto [f, i] = use[e][0];
      const auto [g, j] = use[e][1];
      constrain(f, f, i, g, g, j, static_cast<Index>(e), "2-cell", f);
    }
  }

  /// 3D: the two sides of one 2-cell run its loop in opposite ways.
  void constrain_sides_of_2_cells() {
    const Csr side_of_face = sides_by_2_cell();
    for (std::size_t f = 0; f < side_of_face.rows(); ++f) {
      auto ss = side_of_face.row(f);
      TC_REQUIRE(ss.size() <= 2, TopologyError,
                 "from_incidence: 2-cell "
                     << f << " bounds " << ss.size()
                     << " 3-cells; a 3-map holds at most two per 2-cell (non-manifold)");
      if (ss.size() == 2)
        TC_REQUIRE(uf_.unite_with_parity(ss[0], ss[1], 1), TopologyError,
                   "from_incidence: 2-cell " << f << " cannot be oriented consistently" << not_orientable);
    }
  }

  /// 3D: inside a 3-cell, each edge of its 2-cells bounds exactly two of them.
  void constrain_3_cells() {
    const Csr& vols = in_.faces[3];
    std::vector<EdgeUse> uses;
    std::vector<std::pair<Index, std::size_t>> local_side;  // (side, position) of each local use
    for (std::size_t c = 0; c < vols.rows(); ++c) {
      uses.clear();
      local_side.clear();
      for (std::int64_t s = vols.offsets[c]; s < vols.offsets[c + 1]; ++s) {
        auto edges = loops_.row(static_cast<std::size_t>(vols.indices[static_cast<std::size_t>(s)]));
        for (std::size_t i = 0; i < edges.size(); ++i) {
          uses.push_back({edges[i], static_cast<Index>(local_side.size())});
          local_side.emplace_back(static_cast<Index>(s), i);
        }
      }
      std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
        return a.edge < b.edge || (a.edge == b.edge && a.local < b.local);
      });
      for (std::size_t u = 0; u < uses.size();) {
        std::size_t v = u;
        while (v < uses.size() && uses[v].edge == uses[u].edge) ++v;
        TC_REQUIRE(v - u == 2, TopologyError,
                   "from_incidence: 3-cell " << c << " is not closed: edge " << uses[u].edge << " bounds "
                                             << v - u << " of its 2-cells instead of 2");
        const auto [s, i] = local_side[static_cast<std::size_t>(uses[u].local)];
        const auto [t, j] = local_side[static_cast<std::size_t>(uses[u + 1].local)];
        constrain(s, vols.indices[static_cast<std::size_t>(s)], i, t,
                  vols.indices[static_cast<std::size_t>(t)], j, uses[u].edge, "3-cell",
                  static_cast<Index>(c));
        u = v;
      }
    }
  }

  /// The flip of every side: the lowest side of each component whose 2-cell has a
  /// direction of its own keeps its stored direction. A 2-cell of one or two edges
  /// lists the same edges both ways round: taking its direction would orient its
  /// component by loop_vertices' choice, not by the cells' stored order, and a saved
  /// complex would load reversed.
  std::vector<std::uint8_t> flips(std::size_t sides, const std::function<Index(std::size_t)>& face_of_side) {
    std::vector<std::uint8_t> flip(sides, 0);
    std::vector<std::int8_t> base(sides, -1);
    for (const bool directed_only : {true, false})
      for (std::size_t s = 0; s < sides; ++s) {
        if (directed_only && loops_.row_size(static_cast<std::size_t>(face_of_side(s))) < 3) continue;
        auto [r, p] = uf_.find_with_parity(static_cast<Index>(s));
        if (base[static_cast<std::size_t>(r)] < 0)
          base[static_cast<std::size_t>(r)] = static_cast<std::int8_t>(p);
      }
    for (std::size_t s = 0; s < sides; ++s) {
      auto [r, p] = uf_.find_with_parity(static_cast<Index>(s));
      flip[s] = p ^ static_cast<std::uint8_t>(base[static_cast<std::size_t>(r)]);
    }
    return flip;
  }

 private:
  Index start_of(Index f, std::size_t i) const {
    return starts_[static_cast<std::size_t>(loops_.offsets[static_cast<std::size_t>(f)]) + i];
  }

  /// Side s (on 2-cell fs, at position is) and side t (on ft, at it) use one edge:
  /// they must run it opposite ways.
  void constrain(Index s, Index fs, std::size_t is, Index t, Index ft, std::size_t it, Index edge,
                 const char* where, Index where_id) {
    auto ends = in_.faces[1].row(static_cast<std::size_t>(edge));
    if (ends[0] == ends[1]) return;  // a loop edge runs both ways at once
    const std::uint8_t same_direction = start_of(fs, is) == start_of(ft, it) ? 1 : 0;
    TC_REQUIRE(uf_.unite_with_parity(s, t, same_direction), TopologyError,
               "from_incidence: " << where << " " << where_id << " cannot be oriented consistently at edge "
                                  << edge << not_orientable);
  }

  /// The sides (entries of faces[3]) of each 2-cell.
  Csr sides_by_2_cell() const {
    const Csr& vols = in_.faces[3];
    Csr t;
    t.offsets.assign(loops_.rows() + 1, 0);
    for (Index f : vols.indices) ++t.offsets[static_cast<std::size_t>(f) + 1];
    for (std::size_t f = 0; f < loops_.rows(); ++f) t.offsets[f + 1] += t.offsets[f];
    t.indices.resize(vols.nnz());
    std::vector<std::int64_t> cursor(t.offsets.begin(), t.offsets.end() - 1);
    for (std::size_t s = 0; s < vols.nnz(); ++s)
      t.indices[static_cast<std::size_t>(cursor[static_cast<std::size_t>(vols.indices[s])]++)] =
          static_cast<Index>(s);
    return t;
  }

  const IncidenceData& in_;
  const Csr& loops_;
  UnionFind uf_;
  std::vector<Index> starts_;
};

/// The k-cells of each row of `rows` (a CSR of lower cells per top cell or wall),
/// through `cells_of`, sorted and without repeats.
Csr cells_per_row(std::size_t count, const std::function<void(std::size_t, std::vector<Index>&)>& cells_of) {
  Csr out;
  out.offsets.reserve(count + 1);
  std::vector<Index> row;
  for (std::size_t r = 0; r < count; ++r) {
    row.clear();
    cells_of(r, row);
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    out.push_row(row);
  }
  return out;
}

/// A k-cell (k <= D - 2) of a map has one star: the top cells around it are joined
/// through the (D-1)-cells ("walls") they share that contain it. Two fans of
/// triangles meeting at a vertex (a bowtie), or two cubes sharing only an edge, have
/// two; from such a mesh the map's cell would be two cells under one attribute (an
/// invalid map), so it is refused. Cost: O(incidences of the k-cells with the top
/// cells), one union-find entry per incidence.
void check_stars(const char* kind, std::size_t cells, const Csr& cells_of_top, const Csr& tops_of_wall,
                 const Csr& cells_of_wall, const char* top_kind) {
  const Csr star = cells_of_top.transpose(cells);  // k-cell -> its top cells, ascending
  UnionFind joined(star.nnz());
  auto entry = [&](Index x, Index top) {
    const auto row = star.row(static_cast<std::size_t>(x));
    return static_cast<Index>(star.offsets[static_cast<std::size_t>(x)] +
                              (std::lower_bound(row.begin(), row.end(), top) - row.begin()));
  };
  for (std::size_t w = 0; w < tops_of_wall.rows(); ++w) {
    const auto tops = tops_of_wall.row(w);
    if (tops.size() != 2 || tops[0] == tops[1]) continue;
    for (Index x : cells_of_wall.row(w)) joined.unite(entry(x, tops[0]), entry(x, tops[1]));
  }
  for (std::size_t x = 0; x < star.rows(); ++x) {
    const auto begin = static_cast<Index>(star.offsets[x]), end = static_cast<Index>(star.offsets[x + 1]);
    std::size_t parts = 0;
    for (Index i = begin; i < end; ++i) parts += joined.find(i) == i ? 1 : 0;
    TC_REQUIRE(parts <= 1, TopologyError,
               "from_incidence: " << kind << " " << x << " is where " << parts << " separate groups of "
                                  << top_kind
                                  << " meet, joined by no cell around it (non-manifold); a "
                                     "combinatorial map holds one fan or cycle of cells around each "
                                  << kind);
  }
}

}  // namespace

void DartPlan::check_stars() const {
  const Csr& edges = in_.faces[1];
  const Csr& loops = in_.faces[2];
  std::vector<Index> sv;
  auto loop_of = [&](Index f, std::vector<Index>& out) {
    loop_vertices(f, sv);
    out.insert(out.end(), sv.begin(), sv.end());
  };
  const auto vertices = static_cast<std::size_t>(in_.vertices);
  if (dim_ == 2) {
    const Csr faces_of_edge = loops.transpose(edges.rows());
    const Csr vertices_of_face = cells_per_row(
        loops.rows(), [&](std::size_t f, std::vector<Index>& out) { loop_of(static_cast<Index>(f), out); });
    topocoll::detail::check_stars("vertex", vertices, vertices_of_face, faces_of_edge, edges, "2-cells");
    return;
  }
  const Csr& vols = in_.faces[3];
  const Csr volumes_of_face = vols.transpose(loops.rows());
  const Csr vertices_of_face = cells_per_row(
      loops.rows(), [&](std::size_t f, std::vector<Index>& out) { loop_of(static_cast<Index>(f), out); });
  const Csr vertices_of_volume = cells_per_row(vols.rows(), [&](std::size_t c, std::vector<Index>& out) {
    for (Index f : vols.row(c)) loop_of(f, out);
  });
  topocoll::detail::check_stars("vertex", vertices, vertices_of_volume, volumes_of_face, vertices_of_face,
                                "3-cells");
  const Csr edges_of_volume = cells_per_row(vols.rows(), [&](std::size_t c, std::vector<Index>& out) {
    for (Index f : vols.row(c)) {
      const auto row = loops.row(static_cast<std::size_t>(f));
      out.insert(out.end(), row.begin(), row.end());
    }
  });
  topocoll::detail::check_stars("edge", edges.rows(), edges_of_volume, volumes_of_face, loops, "3-cells");
}

void DartPlan::orient() {
  const Csr& loops = in_.faces[2];
  const std::size_t sides = dim_ == 3 ? in_.faces[3].nnz() : loops.rows();
  SideOrientation orientation(*this, in_, sides);
  if (dim_ == 2) {
    orientation.constrain_2_cells();
  } else {
    orientation.constrain_sides_of_2_cells();
    orientation.constrain_3_cells();
  }
  flip_ = orientation.flips(
      sides, [&](std::size_t s) { return dim_ == 3 ? in_.faces[3].indices[s] : static_cast<Index>(s); });
  total_darts_ = 0;
  if (dim_ == 2) {
    total_darts_ = static_cast<std::int64_t>(loops.nnz());
  } else {
    for (Index f : in_.faces[3].indices)
      total_darts_ += static_cast<std::int64_t>(loops.row_size(static_cast<std::size_t>(f)));
  }
}

void DartPlan::for_each_top_cell(const std::function<void(const TopCellDarts&)>& emit) const {
  const Csr& loops = in_.faces[2];
  TopCellDarts out;
  std::vector<Index> sv;
  std::vector<EdgeUse> uses;

  auto add_side = [&](Index side, Index f) {
    loop_vertices(f, sv);
    auto edges = loops.row(static_cast<std::size_t>(f));
    const std::size_t k = edges.size();
    const bool flip = flip_[static_cast<std::size_t>(side)] != 0;
    const Index first = static_cast<Index>(out.vertex.size());
    out.sides.push_back(first);
    for (std::size_t step = 0; step < k; ++step) {
      const std::size_t pos = flip ? k - 1 - step : step;
      // Against the stored loop, the dart on edge pos starts where that edge ends.
      out.vertex.push_back(flip ? sv[(pos + 1) % k] : sv[pos]);
      out.edge.push_back(edges[pos]);
      out.face.push_back(f);
      out.stored_position.push_back(static_cast<Index>(pos));
      out.flipped.push_back(flip ? 1 : 0);
      out.beta1.push_back(first + static_cast<Index>((step + 1) % k));
      out.beta2.push_back(-1);
    }
  };
  auto clear = [&] {
    out.vertex.clear();
    out.edge.clear();
    out.face.clear();
    out.stored_position.clear();
    out.flipped.clear();
    out.beta1.clear();
    out.beta2.clear();
    out.sides.clear();
  };

  if (dim_ == 2) {
    for (std::size_t f = 0; f < loops.rows(); ++f) {
      clear();
      out.top = static_cast<Index>(f);
      add_side(static_cast<Index>(f), static_cast<Index>(f));
      out.sides.push_back(static_cast<Index>(out.vertex.size()));
      emit(out);
    }
    return;
  }
  const Csr& vols = in_.faces[3];
  for (std::size_t c = 0; c < vols.rows(); ++c) {
    clear();
    out.top = static_cast<Index>(c);
    for (std::int64_t s = vols.offsets[c]; s < vols.offsets[c + 1]; ++s)
      add_side(static_cast<Index>(s), vols.indices[static_cast<std::size_t>(s)]);
    out.sides.push_back(static_cast<Index>(out.vertex.size()));
    uses.clear();
    for (std::size_t i = 0; i < out.edge.size(); ++i) uses.push_back({out.edge[i], static_cast<Index>(i)});
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
      return a.edge < b.edge || (a.edge == b.edge && a.local < b.local);
    });
    for (std::size_t u = 0; u + 1 < uses.size(); u += 2) {
      out.beta2[static_cast<std::size_t>(uses[u].local)] = uses[u + 1].local;
      out.beta2[static_cast<std::size_t>(uses[u + 1].local)] = uses[u].local;
    }
    emit(out);
  }
}

}  // namespace topocoll::detail
