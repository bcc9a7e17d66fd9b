#pragma once
// The CGAL backend: a Linear_cell_complex_for_combinatorial_map<D, 3> whose cells
// of every dimension carry an attribute holding the cell's dense id. Included by
// exactly one translation unit per dimension (map_backend_2.cpp, map_backend_3.cpp):
// instantiating the map is what makes CGAL code slow to compile.
//
// Worker threads never touch the map: CGAL iterators and marks are map-wide state.
// Everything here runs on the calling thread, and the parallel layers read Views.
#include <CGAL/Linear_cell_complex_for_combinatorial_map.h>

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "complex/backend.hpp"
#include "complex/dart_plan.hpp"
#include "core/check.hpp"
#include "topocoll/complex/complex.hpp"
#include "view/loops.hpp"

namespace topocoll::detail {

/// A union-find used to simulate identifications before making them.
class Identification {
 public:
  explicit Identification(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i) parent_[i] = static_cast<Index>(i);
  }
  Index find(Index a) {
    while (parent_[static_cast<std::size_t>(a)] != a)
      a = parent_[static_cast<std::size_t>(a)] =
          parent_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(a)])];
    return a;
  }
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }

 private:
  std::vector<Index> parent_;
};

template <int D>
struct MapItems {
  template <class Refs>
  struct Dart_wrapper {
    using Vertex = CGAL::Cell_attribute_with_point<Refs, Index>;
    using Cell = CGAL::Cell_attribute<Refs, Index>;
    using Attributes =
        std::conditional_t<D == 3, std::tuple<Vertex, Cell, Cell, Cell>, std::tuple<Vertex, Cell, Cell>>;
  };
};

template <int D>
using Lcc =
    CGAL::Linear_cell_complex_for_combinatorial_map<D, 3, CGAL::Linear_cell_complex_traits<3>, MapItems<D>>;

template <int D>
class MapBackend final : public Backend {
 public:
  using Map = Lcc<D>;
  using Dart = typename Map::Dart_handle;
  using Point = typename Map::Point;
  template <int i>
  using Handle = typename Map::template Attribute_handle<i>::type;

  MapBackend() = default;
  MapBackend(const MapBackend& other) : map_(other.map_) {}

  void build(const IncidenceData& in, std::span<const double> xyz) {
    const DartPlan plan(in);
    map_.darts().reserve(static_cast<std::size_t>(plan.total_darts()));
    std::vector<Handle<0>> vertices(static_cast<std::size_t>(in.vertices));
    map_.template attributes<0>().reserve(vertices.size());
    for (std::size_t v = 0; v < vertices.size(); ++v) {
      vertices[v] = map_.create_vertex_attribute(Point(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]));
      vertices[v]->info() = static_cast<Index>(v);
    }
    std::vector<Handle<1>> edges = create_cells<1>(in.count(1));
    std::vector<Handle<2>> faces = create_cells<2>(in.count(2));
    std::vector<Handle<D>> volumes;  // D = 3 only
    if constexpr (D == 3) volumes = create_cells<D>(in.count(3));

    // Where the second use of a 2-cell (D = 3) or an edge (D = 2) finds its partner.
    std::vector<Dart> first_use(static_cast<std::size_t>(in.count(D - 1)), Map::null_handle);
    std::vector<std::uint8_t> first_flipped(D == 3 ? first_use.size() : 0, 0);
    std::vector<Dart> local;
    plan.for_each_top_cell([&](const TopCellDarts& t) {
      const std::size_t n = t.vertex.size();
      local.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        Dart d = map_.create_dart();
        local[i] = d;
        map_.template set_dart_attribute<0>(d, vertices[static_cast<std::size_t>(t.vertex[i])]);
        map_.template set_dart_attribute<1>(d, edges[static_cast<std::size_t>(t.edge[i])]);
        map_.template set_dart_attribute<2>(d, faces[static_cast<std::size_t>(t.face[i])]);
        if constexpr (D == 3)
          map_.template set_dart_attribute<3>(d, volumes[static_cast<std::size_t>(t.top)]);
      }
      for (std::size_t i = 0; i < n; ++i)
        map_.basic_link_beta_1(local[i], local[static_cast<std::size_t>(t.beta1[i])]);
      if constexpr (D == 3) {
        for (std::size_t i = 0; i < n; ++i)
          if (static_cast<std::size_t>(t.beta2[i]) > i)
            map_.template basic_link_beta_for_involution<2>(local[i],
                                                            local[static_cast<std::size_t>(t.beta2[i])]);
        // The first side of each 2-cell is remembered by its dart at stored
        // position 0; the second side is sewn onto it position by position.
        for (std::size_t s = 0; s + 1 < t.sides.size(); ++s) {
          const auto begin = static_cast<std::size_t>(t.sides[s]),
                     end = static_cast<std::size_t>(t.sides[s + 1]);
          const auto f = static_cast<std::size_t>(t.face[begin]);
          if (first_use[f] == Map::null_handle) {
            for (std::size_t i = begin; i < end; ++i)
              if (t.stored_position[i] == 0) first_use[f] = local[i];
            first_flipped[f] = t.flipped[begin];
            continue;
          }
          for (std::size_t i = begin; i < end; ++i) {
            Dart partner = first_use[f];
            for (Index step = 0; step < t.stored_position[i]; ++step)
              partner = first_flipped[f] ? map_.template beta<0>(partner) : map_.template beta<1>(partner);
            map_.template basic_link_beta_for_involution<3>(local[i], partner);
          }
        }
      } else {
        for (std::size_t i = 0; i < n; ++i) {
          Dart& first = first_use[static_cast<std::size_t>(t.edge[i])];
          if (first == Map::null_handle)
            first = local[i];
          else
            map_.template basic_link_beta_for_involution<2>(first, local[i]);
        }
      }
    });
  }

  int dimension() const override { return D; }

  Counts counts() const override {
    Counts c{};
    c[0] = static_cast<CellId>(map_.template number_of_attributes<0>());
    c[1] = static_cast<CellId>(map_.template number_of_attributes<1>());
    c[2] = static_cast<CellId>(map_.template number_of_attributes<2>());
    if constexpr (D == 3) c[3] = static_cast<CellId>(map_.template number_of_attributes<3>());
    return c;
  }

  std::unique_ptr<View> snapshot(std::uint64_t version) const override {
    auto view = std::make_unique<View>(D, version);
    const Counts n = counts();
    view->set_counts(n);
    const auto edge_darts = darts_by_id<1>(n[1]);
    const auto face_darts = darts_by_id<2>(n[2]);

    Csr& edges = view->mutable_faces(1);
    edges.offsets.resize(static_cast<std::size_t>(n[1]) + 1);
    edges.indices.resize(2 * static_cast<std::size_t>(n[1]));
    for (std::size_t e = 0; e < edge_darts.size(); ++e) {
      const Index a = vertex_id(edge_darts[e]);
      const Index b = vertex_id(m().template beta<1>(edge_darts[e]));
      edges.offsets[e + 1] = static_cast<std::int64_t>(2 * (e + 1));
      edges.indices[2 * e] = std::min(a, b);
      edges.indices[2 * e + 1] = std::max(a, b);
    }

    // 2-cells: the loop as seen from the lowest-id side, from the smallest edge id.
    Csr& loops = view->mutable_faces(2);
    Csr& loop_vertices = view->mutable_loops();
    std::vector<Dart> start(face_darts.size());
    loops.offsets.assign(face_darts.size() + 1, 0);
    for (std::size_t f = 0; f < face_darts.size(); ++f) {
      const Dart d = canonical_side(face_darts[f]);
      Dart best = d, x = d;
      std::int64_t size = 0;
      do {
        if (edge_id(x) < edge_id(best)) best = x;
        ++size;
        x = m().template beta<1>(x);
      } while (x != d);
      start[f] = best;
      loops.offsets[f + 1] = loops.offsets[f] + size;
    }
    loops.indices.resize(static_cast<std::size_t>(loops.offsets.back()));
    loop_vertices.offsets = loops.offsets;
    loop_vertices.indices.resize(loops.indices.size());
    for (std::size_t f = 0; f < face_darts.size(); ++f) {
      auto k = static_cast<std::size_t>(loops.offsets[f]);
      Dart x = start[f];
      do {
        loops.indices[k] = edge_id(x);
        loop_vertices.indices[k] = vertex_id(x);
        ++k;
        x = m().template beta<1>(x);
      } while (x != start[f]);
    }

    auto& sign = view->mutable_top_orientation();
    if constexpr (D == 3) {
      Csr& vols = view->mutable_faces(3);
      vols.offsets.assign(static_cast<std::size_t>(n[3]) + 1, 0);
      for (std::size_t f = 0; f < face_darts.size(); ++f) {
        ++vols.offsets[static_cast<std::size_t>(volume_id(face_darts[f])) + 1];
        if (!m().template is_free<3>(face_darts[f]))
          ++vols.offsets[static_cast<std::size_t>(volume_id(m().template beta<3>(face_darts[f]))) + 1];
      }
      for (std::size_t c = 0; c < static_cast<std::size_t>(n[3]); ++c) vols.offsets[c + 1] += vols.offsets[c];
      vols.indices.resize(static_cast<std::size_t>(vols.offsets.back()));
      sign.resize(vols.indices.size());
      std::vector<std::int64_t> cursor(vols.offsets.begin(), vols.offsets.end() - 1);
      // 2-cells are visited by increasing id, so every row comes out sorted; a
      // 2-cell with both sides on one 3-cell is listed twice, canonical side first.
      for (std::size_t f = 0; f < face_darts.size(); ++f) {
        const Dart canonical = canonical_side(face_darts[f]);
        auto put = [&](Dart side, std::int8_t s) {
          const auto k = static_cast<std::size_t>(cursor[static_cast<std::size_t>(volume_id(side))]++);
          vols.indices[k] = static_cast<Index>(f);
          sign[k] = s;
        };
        put(canonical, 1);
        if (!m().template is_free<3>(canonical)) put(m().template beta<3>(canonical), -1);
      }
    } else {
      // The incidence sign of (2-cell, edge): +1 when the loop runs the edge from
      // its first (smaller) vertex to its second.
      sign = loop_signs(edges, loops, loop_vertices);
    }
    view->finish();
    return view;
  }

  /// Records the darts of cell `x` of dimension i, and the darts across them, whose
  /// cells' rows an operation on it may change (its faces, its cofaces, the cells on
  /// its other side); with their neighbours around their 2-cells, which outlive a
  /// contraction or removal of x.
  template <int i>
  void touch(Dart x) {
    // Each dart once (a mark on the calling thread): operations in a row touch the
    // same cells, and the list would otherwise hold every dart many times.
    auto record = [&](Dart y) {
      if (map_.is_marked(y, touched_mark_)) return;
      map_.mark(y, touched_mark_);
      touched_.push_back(y);
    };
    auto near = [&](Dart y) {
      record(y);
      record(map_.template beta<0>(y));
      record(map_.template beta<1>(y));
    };
    for (auto it = map_.template darts_of_cell<i>(x).begin(); it != map_.template darts_of_cell<i>(x).end();
         ++it) {
      const Dart y = it;
      near(y);
      if (!map_.template is_free<D>(y)) near(map_.template beta<D>(y));
    }
  }

  std::unique_ptr<View> view_after_ops(const View& old, const Renumbering& old_to_new,
                                       std::uint64_t version) const override {
    const Counts n = counts();
    // A dart of every touched cell, by its (renumbered) id.
    std::array<std::vector<Dart>, 4> at;
    for (int d = 1; d <= D; ++d)
      at[static_cast<std::size_t>(d)].assign(static_cast<std::size_t>(n[d]), Map::null_handle);
    for (Dart x : touched_) {
      if (!m().is_dart_used(x)) continue;
      for (int d = 1; d <= D; ++d)
        at[static_cast<std::size_t>(d)][static_cast<std::size_t>(cell_id(d, x))] = x;
    }
    // The old cell of each untouched one (renamed only: exactly one old id).
    Renumbering from;
    for (int d = 0; d <= D; ++d) {
      auto& f = from[static_cast<std::size_t>(d)];
      f.assign(static_cast<std::size_t>(n[d]), -1);
      const auto& map = old_to_new[static_cast<std::size_t>(d)];
      for (std::size_t x = 0; x < map.size() && static_cast<CellId>(x) < old.count(d); ++x)
        if (map[x] >= 0)
          f[static_cast<std::size_t>(map[x])] =
              f[static_cast<std::size_t>(map[x])] == -1 ? static_cast<Index>(x) : -2;
    }
    auto renamed = [&](int d, Index x, Index& out) {
      const auto& map = old_to_new[static_cast<std::size_t>(d)];
      if (x < 0 || static_cast<std::size_t>(x) >= map.size() || map[static_cast<std::size_t>(x)] < 0)
        return false;
      out = map[static_cast<std::size_t>(x)];
      return true;
    };
    auto view = std::make_unique<View>(D, version);
    view->set_counts(n);

    Csr& edges = view->mutable_faces(1);
    edges.offsets.resize(static_cast<std::size_t>(n[1]) + 1);
    edges.indices.resize(2 * static_cast<std::size_t>(n[1]));
    for (std::size_t e = 0; e < static_cast<std::size_t>(n[1]); ++e) {
      Index a = 0, b = 0;
      if (const Dart x = at[1][e]; x != Map::null_handle) {
        a = vertex_id(x);
        b = vertex_id(m().template beta<1>(x));
      } else {
        const Index r = from[1][e];
        if (r < 0) return nullptr;
        const auto row = old.faces(1).row(static_cast<std::size_t>(r));
        if (!renamed(0, row[0], a) || !renamed(0, row[1], b)) return nullptr;
      }
      edges.offsets[e + 1] = static_cast<std::int64_t>(2 * (e + 1));
      edges.indices[2 * e] = std::min(a, b);
      edges.indices[2 * e + 1] = std::max(a, b);
    }

    Csr& loops = view->mutable_faces(2);
    Csr& loop_vertices = view->mutable_loops();
    loops.offsets.assign(1, 0);
    loop_vertices.offsets.assign(1, 0);
    std::vector<Index> es, vs;
    for (std::size_t f = 0; f < static_cast<std::size_t>(n[2]); ++f) {
      es.clear();
      vs.clear();
      if (const Dart x = at[2][f]; x != Map::null_handle) {
        const Dart d = canonical_side(x);
        Dart best = d, y = d;
        do {
          if (edge_id(y) < edge_id(best)) best = y;
          y = m().template beta<1>(y);
        } while (y != d);
        y = best;
        do {
          es.push_back(edge_id(y));
          vs.push_back(vertex_id(y));
          y = m().template beta<1>(y);
        } while (y != best);
      } else {
        const Index r = from[2][f];
        if (r < 0) return nullptr;
        const auto re = old.faces(2).row(static_cast<std::size_t>(r));
        const auto rv = old.loops().row(static_cast<std::size_t>(r));
        es.resize(re.size());
        vs.resize(rv.size());
        for (std::size_t k = 0; k < re.size(); ++k)
          if (!renamed(1, re[k], es[k]) || !renamed(0, rv[k], vs[k])) return nullptr;
        rotate_to_smallest(es, vs);
      }
      loops.push_row(es);
      loop_vertices.push_row(vs);
    }

    auto& sign = view->mutable_top_orientation();
    if constexpr (D == 3) {
      Csr& vols = view->mutable_faces(3);
      vols.offsets.assign(1, 0);
      const auto old_sign = old.top_orientation();
      std::vector<std::pair<Index, std::int8_t>> row;
      std::vector<Index> ids;
      std::vector<Dart> seen;
      for (std::size_t c = 0; c < static_cast<std::size_t>(n[3]); ++c) {
        row.clear();
        if (const Dart x = at[3][c]; x != Map::null_handle) {
          // Each side of a 2-cell on the 3-cell once: +1 if it is the canonical side.
          seen.clear();
          for (auto it = m().template darts_of_cell<3>(x).begin();
               it != m().template darts_of_cell<3>(x).end(); ++it) {
            const Dart y = it;
            if (std::find(seen.begin(), seen.end(), y) != seen.end()) continue;
            for (Dart z : loop(y)) seen.push_back(z);
            if (!m().template is_free<3>(y) && volume_id(m().template beta<3>(y)) == volume_id(y))
              return nullptr;
            row.emplace_back(face_id(y), static_cast<std::int8_t>(canonical_side(y) == y ? 1 : -1));
          }
        } else {
          const Index r = from[3][c];
          if (r < 0) return nullptr;
          const auto faces = old.faces(3).row(static_cast<std::size_t>(r));
          const auto begin = static_cast<std::size_t>(old.faces(3).offsets[static_cast<std::size_t>(r)]);
          for (std::size_t k = 0; k < faces.size(); ++k) {
            Index s = 0;
            if (!renamed(2, faces[k], s)) return nullptr;
            row.emplace_back(s, old_sign[begin + k]);
          }
        }
        if (!push_volume_row(row, vols, sign, ids)) return nullptr;
      }
    } else {
      sign = loop_signs(edges, loops, loop_vertices);
    }
    view->finish();
    return view;
  }

  std::string validate() const override {
    // The combinatorial map's own check, without the messages LCC's prints to stderr
    // (the per-dart vertex check follows below).
    if (!static_cast<const typename Map::Base::Base&>(map_).is_valid(false))
      return "CGAL's is_valid() fails on the combinatorial map";
    for (auto it = m().darts().begin(); it != m().darts().end(); ++it) {
      const Dart d = it;
      if (m().template attribute<0>(d) == Map::null_handle ||
          m().template attribute<1>(d) == Map::null_handle ||
          m().template attribute<2>(d) == Map::null_handle)
        return "a dart has no vertex, edge or 2-cell attribute";
      if constexpr (D == 3)
        if (m().template attribute<3>(d) == Map::null_handle) return "a dart has no 3-cell attribute";
      if (m().template is_free<1>(d)) return "a dart has no successor around its 2-cell (an open 2-cell)";
    }
    const Counts n = counts();
    std::string problem;
    check_ids<0>(n[0], problem);
    check_ids<1>(n[1], problem);
    check_ids<2>(n[2], problem);
    if constexpr (D == 3) check_ids<3>(n[3], problem);
    return problem;
  }

  std::unique_ptr<Backend> clone() const override { return std::make_unique<MapBackend>(*this); }

  std::size_t memory_bytes() const override {
    std::size_t total = map_.darts().capacity() * sizeof(typename Map::Dart);
    total +=
        map_.template attributes<0>().capacity() * sizeof(typename Map::template Attribute_type<0>::type);
    total +=
        map_.template attributes<1>().capacity() * sizeof(typename Map::template Attribute_type<1>::type);
    total +=
        map_.template attributes<2>().capacity() * sizeof(typename Map::template Attribute_type<2>::type);
    if constexpr (D == 3)
      total +=
          map_.template attributes<3>().capacity() * sizeof(typename Map::template Attribute_type<3>::type);
    return total;
  }

  void set_points(std::span<const double> xyz) override {
    auto& vs = map_.template attributes<0>();
    for (auto it = vs.begin(); it != vs.end(); ++it) {
      const auto v = static_cast<std::size_t>(it->info());
      it->point() = Point(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
    }
  }

  bool sew_reoriented() const override { return reoriented_; }

  void sew(std::span<const SewPair> pairs, EditSink& sink) override {
    reoriented_ = false;
    constexpr int k = D - 1;
    const Counts n = counts();
    const char* what = D == 3 ? "2-cell" : "edge";
    // A dry run over union-finds of the vertices and edges finds every problem of
    // the batch before the map changes; it also fixes the darts to sew.
    Identification vertices(static_cast<std::size_t>(n[0])), edges(static_cast<std::size_t>(n[1]));
    std::vector<std::uint8_t> used(static_cast<std::size_t>(n[k]), 0);
    std::vector<std::pair<Dart, Dart>> plan;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const auto a = static_cast<Index>(pairs[p].a), b = static_cast<Index>(pairs[p].b);
      const auto vertex_a = static_cast<Index>(pairs[p].vertex_a),
                 vertex_b = static_cast<Index>(pairs[p].vertex_b);
      TC_REQUIRE(a != b, TopologyError,
                 "Complex::sew: pair " << p << ": cannot sew " << what << " " << a << " onto itself");
      for (Index c : {a, b}) {
        TC_REQUIRE(!used[static_cast<std::size_t>(c)]++, TopologyError,
                   "Complex::sew: pair " << p << ": " << what << " " << c << " is sewn twice in one batch");
      }
      Dart da = find_dart<k>(a), db = find_dart<k>(b);
      for (auto [id, d] : {std::pair{a, da}, std::pair{b, db}})
        TC_REQUIRE(map_.template is_free<D>(d), TopologyError,
                   "Complex::sew: pair " << p << ": " << what << " " << id
                                         << " is not on the boundary (it already bounds two " << D
                                         << "-cells)");
      Dart d1 = Map::null_handle, d2 = Map::null_handle;
      std::vector<Dart> xs, ys;  // the darts that sew<D> pairs, in order
      if constexpr (D == 3) {
        const std::vector<Dart> loop_a = loop(da), loop_b = loop(db);
        TC_REQUIRE(loop_a.size() == loop_b.size(), TopologyError,
                   "Complex::sew: pair " << p << ": 2-cells " << a << " and " << b << " have "
                                         << loop_a.size() << " and " << loop_b.size() << " edges");
        // sew<3>(d1, d2) identifies the origin of d1 with the end of d2 and runs the
        // two loops in opposite directions.
        for (Dart x : loop_a)
          if (vertex_id(x) == vertex_a) d1 = x;
        for (Dart y : loop_b)
          if (vertex_id(map_.template beta<1>(y)) == vertex_b) d2 = y;
        TC_REQUIRE(d1 != Map::null_handle, ValueError,
                   "Complex::sew: pair " << p << ": vertex " << vertex_a << " is not on 2-cell " << a);
        TC_REQUIRE(d2 != Map::null_handle, ValueError,
                   "Complex::sew: pair " << p << ": vertex " << vertex_b << " is not on 2-cell " << b);
        for (Dart x = d1, y = d2; xs.size() < loop_a.size();
             x = map_.template beta<1>(x), y = map_.template beta<0>(y)) {
          xs.push_back(x);
          ys.push_back(y);
        }
      } else {
        // A boundary edge has one dart, whose direction its 2-cell fixes:
        // sew<2>(da, db) pairs the origin of da with the end of db.
        const Index a0 = vertex_id(da), a1 = vertex_id(map_.template beta<1>(da));
        const Index b0 = vertex_id(db), b1 = vertex_id(map_.template beta<1>(db));
        TC_REQUIRE(vertex_a == a0 || vertex_a == a1, ValueError,
                   "Complex::sew: pair " << p << ": vertex " << vertex_a << " is not on edge " << a);
        TC_REQUIRE(vertex_b == b0 || vertex_b == b1, ValueError,
                   "Complex::sew: pair " << p << ": vertex " << vertex_b << " is not on edge " << b);
        const bool fits = (vertex_a == a0 && vertex_b == b1) || (vertex_a == a1 && vertex_b == b0);
        if (!fits) {
          TC_REQUIRE(pairs.size() == 1 && !connected(da, db), TopologyError,
                     "Complex::sew: pair "
                         << p << ": pairing vertex " << vertex_a << " with " << vertex_b << " glues edges "
                         << a << " and " << b
                         << " against the orientation of their component; the result would be "
                            "non-orientable, which a combinatorial map cannot hold"
                         << (pairs.size() > 1 ? " (a pair that needs its component turned over "
                                                "must be sewn alone)"
                                              : ""));
          reoriented_ = true;
          map_.reverse_orientation_connected_component(db);
          dart_cache_valid_ = false;
          db = find_dart<k>(b);
        }
        d1 = da;
        d2 = db;
        xs = {da};
        ys = {db};
      }
      // Fold check: an edge pair already identified is fine; an edge identified
      // with another edge of the other cell would fold the gluing onto itself.
      for (std::size_t i = 0; i < xs.size(); ++i) {
        const Index ex = edges.find(edge_id(xs[i])), ey = edges.find(edge_id(ys[i]));
        if (ex == ey) continue;
        for (std::size_t j = 0; j < xs.size(); ++j)
          TC_REQUIRE(j == i || (edges.find(edge_id(ys[j])) != ex && edges.find(edge_id(xs[j])) != ey),
                     TopologyError,
                     "Complex::sew: pair " << p << ": the pairing of " << what << "s " << a << " and " << b
                                           << " folds edge " << edge_id(xs[i])
                                           << " onto another edge of the same cells");
      }
      for (std::size_t i = 0; i < xs.size(); ++i) {
        edges.unite(edge_id(xs[i]), edge_id(ys[i]));
        vertices.unite(vertex_id(xs[i]), vertex_id(map_.template beta<1>(ys[i])));
        vertices.unite(vertex_id(map_.template beta<1>(xs[i])), vertex_id(ys[i]));
      }
      TC_REQUIRE(map_.template is_sewable<D>(d1, d2), TopologyError,
                 "Complex::sew: pair " << p << ": CGAL reports " << what << "s " << a << " and " << b
                                       << " as not sewable");
      plan.emplace_back(d1, d2);
    }
    install_merge_hooks(sink);
    for (auto [d1, d2] : plan) map_.template sew<D>(d1, d2);
    remove_merge_hooks();
    dart_cache_valid_ = false;
  }

  // -- Local operations ----------------------------------------------------------

  void begin_ops(EditSink& sink) override {
    sink_ = &sink;
    slots_.clear();
    slot_of_dart_.clear();
    touched_.clear();
    touched_mark_ = map_.get_new_mark();
    const Counts n = counts();
    for (int d = 0; d <= D; ++d) dart_of_[d] = darts_by_id_dim(d, n[d]);
    install_merge_hooks(sink);
    install_split_hooks(sink);
  }

  void end_ops() override {
    // Removed darts took their marks with them; the others give theirs back.
    for (Dart x : touched_)
      if (map_.is_dart_used(x) && map_.is_marked(x, touched_mark_)) map_.unmark(x, touched_mark_);
    map_.free_mark(touched_mark_);
    remove_merge_hooks();
    remove_split_hooks();
    sink_ = nullptr;
    slots_.clear();
    slot_of_dart_.clear();
    dart_cache_valid_ = false;
  }

  Slot cell_slot(int d, Index id) override {
    TC_REQUIRE(d >= 0 && d <= D, ValueError, "Complex::edit: no " << d << "-cells in a " << D << "-complex");
    const auto& table = dart_of_[static_cast<std::size_t>(d)];
    TC_REQUIRE(id >= 0 && static_cast<std::size_t>(id) < table.size(), IndexError,
               "Complex::edit: " << d << "-cell " << id << " does not exist (0.." << table.size() << ")");
    const Dart x = table[static_cast<std::size_t>(id)];
    // A cell whose dart went with a removal earlier in the edit is gone.
    TC_REQUIRE(x != Map::null_handle && map_.is_dart_used(x), TopologyError,
               "Complex::edit: " << d << "-cell " << id << " was removed (or merged) earlier in this edit");
    return keep(x);
  }

  Index slot_id(int d, Slot s) const override { return cell_id(d, dart(s)); }
  bool slot_alive(Slot s) const override {
    return s >= 0 && static_cast<std::size_t>(s) < slots_.size() &&
           slots_[static_cast<std::size_t>(s)] != Map::null_handle;
  }

  std::pair<Slot, Slot> split_edge(Slot edge) override {
    const Dart d = dart(edge);
    const Index old = edge_id(d);
    auto vertex = map_.create_vertex_attribute(map_.point(d));
    vertex->info() = sink_->create(0);
    touch<1>(d);
    const Dart v = map_.insert_cell_0_in_cell_1(d, vertex);
    touch<0>(v);
    // v starts the half after the new vertex, d stays on the first: the new edge
    // is v's half whichever of them the split hook gave the new id.
    const Dart half = v;
    TC_REQUIRE(edge_id(half) != edge_id(d) && (edge_id(half) == old || edge_id(d) == old), std::logic_error,
               "internal error: split_edge made no new edge");
    return {keep(v), keep(half)};
  }

  std::pair<Slot, Slot> split_face(Slot face, Slot a, Slot b) override {
    const Dart f = dart(face);
    const auto va = map_.template attribute<0>(dart(a)), vb = map_.template attribute<0>(dart(b));
    Dart da = Map::null_handle, db = Map::null_handle;
    std::size_t ia = 0, ib = 0, size = 0;
    for (Dart x = f;;) {
      if (map_.template attribute<0>(x) == va) {
        da = x;
        ia = size;
      }
      if (map_.template attribute<0>(x) == vb) {
        db = x;
        ib = size;
      }
      ++size;
      x = map_.template beta<1>(x);
      if (x == f) break;
    }
    const Index fid = face_id(f);
    TC_REQUIRE(da != Map::null_handle && db != Map::null_handle, TopologyError,
               "Complex::edit: split_face: vertices " << va->info() << " and " << vb->info()
                                                      << " are not both on 2-cell " << fid);
    const std::size_t gap = ia > ib ? ia - ib : ib - ia;
    TC_REQUIRE(da != db && gap != 1 && gap + 1 != size, TopologyError,
               "Complex::edit: split_face: vertices "
                   << va->info() << " and " << vb->info() << " of 2-cell " << fid
                   << " are the same or adjacent; the new edge would bound a 2-gon");
    TC_REQUIRE(map_.is_insertable_cell_1_in_cell_2(da, db), TopologyError,
               "Complex::edit: split_face: CGAL cannot insert an edge between vertices "
                   << va->info() << " and " << vb->info() << " of 2-cell " << fid);
    touch<2>(da);
    const Dart e = map_.insert_cell_1_in_cell_2(da, db);
    name_new_cells(e);
    touch<1>(e);
    // The part the handle's dart f is not in, whichever of them kept the old id.
    const Dart part = face_id(e) != face_id(f) ? e : map_.template beta<2>(e);
    return {keep(e), keep(part)};
  }

  std::pair<Slot, Slot> split_volume(Slot volume, std::span<const Slot> loop) override {
    if constexpr (D != 3) {
      TC_FAIL(TopologyError, "Complex::edit: split_volume needs a 3-complex");
    } else {
      const Dart c = dart(volume);
      const Index cid = volume_id(c);
      TC_REQUIRE(loop.size() >= 3, TopologyError,
                 "Complex::edit: split_volume: a loop of " << loop.size() << " vertices (at least 3)");
      std::vector<Dart> in_volume;
      for (auto it = map_.template darts_of_cell<3>(c).begin(); it != map_.template darts_of_cell<3>(c).end();
           ++it)
        in_volume.push_back(it);
      std::vector<Dart> path;
      for (std::size_t k = 0; k < loop.size(); ++k) {
        const auto from = map_.template attribute<0>(dart(loop[k]));
        const auto to = map_.template attribute<0>(dart(loop[(k + 1) % loop.size()]));
        Dart step = Map::null_handle;
        for (Dart x : in_volume)
          if (map_.template attribute<0>(x) == from &&
              map_.template attribute<0>(map_.template beta<1>(x)) == to)
            step = x;
        TC_REQUIRE(step != Map::null_handle, TopologyError,
                   "Complex::edit: split_volume: no edge of 3-cell "
                       << cid << " runs from vertex " << from->info() << " to vertex " << to->info()
                       << " (the loop must follow edges of the 3-cell)");
        path.push_back(step);
      }
      TC_REQUIRE(
          map_.is_insertable_cell_2_in_cell_3(path.begin(), path.end()), TopologyError,
          "Complex::edit: split_volume: CGAL cannot insert a 2-cell along this loop in 3-cell " << cid);
      touch<3>(c);
      const Dart f = map_.insert_cell_2_in_cell_3(path.begin(), path.end());
      name_new_cells(f);
      touch<2>(f);
      const Dart part = volume_id(f) != volume_id(c) ? f : map_.template beta<3>(f);
      return {keep(f), keep(part)};
    }
  }

  void remove(int d, Slot cell) override {
    const Dart x = dart(cell);
    const Index id = cell_id(d, x);
    bool ok = false;
    switch (d) {
      case 0:
        ok = map_.template is_removable<0>(x);
        break;
      case 1:
        ok = map_.template is_removable<1>(x);
        break;
      case 2:
        ok = map_.template is_removable<2>(x);
        break;
      case 3:
        ok = D == 3;
        break;
      default:
        break;
    }
    TC_REQUIRE(ok, TopologyError,
               "Complex::edit: remove: " << d << "-cell " << id << " cannot be removed (more than two "
                                         << d + 1 << "-cells meet on it)");
    std::vector<Dart> going;
    switch (d) {
      case 0:
        touch<0>(x);
        going = darts_of<0>(x);
        break;
      case 1:
        touch<1>(x);
        going = darts_of<1>(x);
        break;
      case 2:
        touch<2>(x);
        going = darts_of<2>(x);
        break;
      default:
        if constexpr (D == 3) {
          touch<3>(x);
          going = darts_of<3>(x);
        }
        break;
    }
    switch (d) {
      case 0:
        map_.template remove_cell<0>(x);
        break;
      case 1:
        map_.template remove_cell<1>(x);
        break;
      case 2:
        map_.template remove_cell<2>(x);
        break;
      default:
        if constexpr (D == 3) map_.template remove_cell<3>(x);
        break;
    }
    kill_slots_of(going);
  }

  void contract_edge(Slot edge) override {
    const Dart x = dart(edge);
    const Index id = edge_id(x);
    TC_REQUIRE(map_.template is_contractible<1>(x), TopologyError,
               "Complex::edit: contract: edge " << id << " cannot be contracted");
    touch<1>(x);
    const std::vector<Dart> going = darts_of<1>(x);
    map_.template contract_cell<1>(x);
    kill_slots_of(going);
  }

  std::vector<CellId> face_vertex_ids(Slot face) const override {
    std::vector<CellId> out;
    const Dart f = dart(face);
    Dart x = f;
    do {
      out.push_back(vertex_id(x));
      x = m().template beta<1>(x);
    } while (x != f);
    return out;
  }

  std::vector<Slot> face_vertices(Slot face) override {
    std::vector<Slot> out;
    const Dart f = dart(face);
    Dart x = f;
    do {
      out.push_back(keep(x));
      x = map_.template beta<1>(x);
    } while (x != f);
    return out;
  }

  std::array<std::vector<std::uint32_t>, 4> id_use(const Counts& rows) const override {
    std::array<std::vector<std::uint32_t>, 4> use;
    count_ids<0>(rows[0], use[0]);
    count_ids<1>(rows[1], use[1]);
    count_ids<2>(rows[2], use[2]);
    if constexpr (D == 3) count_ids<3>(rows[3], use[3]);
    return use;
  }

  void renumber(const Renumbering& old_to_new) override {
    renumber_ids<0>(old_to_new[0]);
    renumber_ids<1>(old_to_new[1]);
    renumber_ids<2>(old_to_new[2]);
    if constexpr (D == 3) renumber_ids<3>(old_to_new[3]);
    dart_cache_valid_ = false;
  }

  Map& map() { return map_; }
  const Map& map() const { return map_; }

 private:
  // CGAL's const overloads hand out const handles that its own non-const calls do
  // not take; reading through a non-const reference keeps one handle type.
  Map& m() const { return const_cast<Map&>(map_); }

  template <int i>
  std::vector<Handle<i>> create_cells(CellId count) {
    std::vector<Handle<i>> cells(static_cast<std::size_t>(count));
    map_.template attributes<i>().reserve(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      cells[c] = map_.template create_attribute<i>();
      cells[c]->info() = static_cast<Index>(c);
    }
    return cells;
  }

  Index vertex_id(Dart d) const { return m().template attribute<0>(d)->info(); }
  Index edge_id(Dart d) const { return m().template attribute<1>(d)->info(); }
  Index volume_id(Dart d) const { return m().template attribute<D>(d)->info(); }

  Dart canonical_side(Dart d) const {
    if constexpr (D == 3) {
      if (!m().template is_free<3>(d)) {
        const Dart o = m().template beta<3>(d);
        if (volume_id(o) < volume_id(d)) return o;
      }
    }
    return d;
  }

  std::vector<Dart> loop(Dart d) const {
    std::vector<Dart> out;
    Dart x = d;
    do {
      out.push_back(x);
      x = m().template beta<1>(x);
    } while (x != d);
    return out;
  }

  template <int i>
  std::vector<Dart> darts_by_id(CellId count) const {
    std::vector<Dart> out(static_cast<std::size_t>(count), Map::null_handle);
    auto& cells = m().template attributes<i>();
    for (auto it = cells.begin(); it != cells.end(); ++it)
      out[static_cast<std::size_t>(it->info())] = it->dart();
    return out;
  }

  template <int i>
  Dart find_dart(Index id) {
    if (!dart_cache_valid_) {
      const Counts n = counts();
      dart_cache_[0] = darts_by_id<0>(n[0]);
      dart_cache_[1] = darts_by_id<1>(n[1]);
      dart_cache_[2] = darts_by_id<2>(n[2]);
      if constexpr (D == 3) dart_cache_[3] = darts_by_id<3>(n[3]);
      dart_cache_valid_ = true;
    }
    return dart_cache_[i][static_cast<std::size_t>(id)];
  }

  bool connected(Dart from, Dart to) const {
    // A search over darts with a mark: this runs on the calling thread only.
    Map& map = m();
    const auto mark = map.get_new_mark();
    std::vector<Dart> todo{from};
    map.mark(from, mark);
    bool found = false;
    for (std::size_t i = 0; i < todo.size() && !found; ++i) {
      const Dart x = todo[i];
      if (x == to) found = true;
      for (unsigned j = 0; j <= static_cast<unsigned>(D); ++j) {
        if (map.is_free(x, j)) continue;
        const Dart y = map.beta(x, j);
        if (!map.is_marked(y, mark)) {
          map.mark(y, mark);
          todo.push_back(y);
        }
      }
    }
    for (Dart x : todo) map.unmark(x, mark);
    map.free_mark(mark);
    return found;
  }

  void install_merge_hooks(EditSink& sink) {
    map_.template onmerge_functor<0>() = [&sink](auto& s, auto& a) { sink.merge(0, s.info(), a.info()); };
    map_.template onmerge_functor<1>() = [&sink](auto& s, auto& a) { sink.merge(1, s.info(), a.info()); };
    map_.template onmerge_functor<2>() = [&sink](auto& s, auto& a) { sink.merge(2, s.info(), a.info()); };
    if constexpr (D == 3)
      map_.template onmerge_functor<3>() = [&sink](auto& s, auto& a) { sink.merge(3, s.info(), a.info()); };
  }

  void remove_merge_hooks() {
    map_.template onmerge_functor<0>().clear();
    map_.template onmerge_functor<1>().clear();
    map_.template onmerge_functor<2>().clear();
    if constexpr (D == 3) map_.template onmerge_functor<3>().clear();
  }

  template <int i>
  void count_ids(CellId rows, std::vector<std::uint32_t>& use) const {
    use.assign(static_cast<std::size_t>(rows), 0);
    auto& cells = m().template attributes<i>();
    for (auto it = cells.begin(); it != cells.end(); ++it) {
      const Index id = it->info();
      if (id >= 0 && static_cast<CellId>(id) < rows) ++use[static_cast<std::size_t>(id)];
    }
  }

  template <int i>
  void check_ids(CellId count, std::string& problem) const {
    if (!problem.empty()) return;
    std::vector<std::uint8_t> seen(static_cast<std::size_t>(count), 0);
    auto& cells = m().template attributes<i>();
    for (auto it = cells.begin(); it != cells.end(); ++it) {
      const Index id = it->info();
      if (id < 0 || static_cast<CellId>(id) >= count || seen[static_cast<std::size_t>(id)]++) {
        problem = "the ids of the " + std::to_string(i) + "-cells are not dense and unique (id " +
                  std::to_string(id) + ")";
        return;
      }
      if (it->dart() == Map::null_handle || m().template attribute<i>(it->dart()) != it) {
        problem = "the " + std::to_string(i) + "-cell " + std::to_string(id) + " has an inconsistent dart";
        return;
      }
    }
  }

  template <int i>
  void renumber_ids(const std::vector<Index>& old_to_new) {
    auto& cells = map_.template attributes<i>();
    for (auto it = cells.begin(); it != cells.end(); ++it)
      it->info() = old_to_new[static_cast<std::size_t>(it->info())];
  }

  Dart dart(Slot s) const {
    TC_REQUIRE(s >= 0 && static_cast<std::size_t>(s) < slots_.size() &&
                   slots_[static_cast<std::size_t>(s)] != Map::null_handle,
               TopologyError, "Complex::edit: a cell handle that an earlier operation removed");
    return slots_[static_cast<std::size_t>(s)];
  }
  /// The slot of a dart: one per dart, however often it is asked for.
  Slot keep(Dart d) {
    const auto [it, made] = slot_of_dart_.try_emplace(&*d, static_cast<Slot>(slots_.size()));
    if (made) slots_.push_back(d);
    return it->second;
  }

  template <int i>
  std::vector<Dart> darts_of(Dart x) {
    std::vector<Dart> out;
    for (auto it = map_.template darts_of_cell<i>(x).begin(); it != map_.template darts_of_cell<i>(x).end();
         ++it)
      out.push_back(it);
    return out;
  }
  Index face_id(Dart d) const { return m().template attribute<2>(d)->info(); }
  Index cell_id(int d, Dart x) const {
    switch (d) {
      case 0:
        return vertex_id(x);
      case 1:
        return edge_id(x);
      case 2:
        return face_id(x);
      default:
        return volume_id(x);
    }
  }
  std::vector<Dart> darts_by_id_dim(int d, CellId count) const {
    switch (d) {
      case 0:
        return darts_by_id<0>(count);
      case 1:
        return darts_by_id<1>(count);
      case 2:
        return darts_by_id<2>(count);
      default:
        if constexpr (D == 3) return darts_by_id<3>(count);
        return {};
    }
  }

  /// Cells that an insertion made without an attribute (the new edge of a split
  /// 2-cell, the new 2-cell of a split 3-cell) get one, with a new id.
  void name_new_cells(Dart d) {
    if (map_.template attribute<1>(d) == Map::null_handle) {
      auto e = map_.template create_attribute<1>();
      e->info() = sink_->create(1);
      map_.template set_attribute<1>(d, e);
    }
    if (map_.template attribute<2>(d) == Map::null_handle) {
      auto f = map_.template create_attribute<2>();
      f->info() = sink_->create(2);
      map_.template set_attribute<2>(d, f);
    }
  }

  /// After a removal: slots whose dart is gone cannot be used.
  /// `going` are the darts of the cell an operation removed (looked up before it):
  /// the slots on them cannot be used (found through the index, not a scan of every
  /// slot: a removal costs its own darts, not the edit's slots).
  void kill_slots_of(const std::vector<Dart>& going) {
    for (Dart g : going) {
      if (map_.is_dart_used(g)) continue;
      if (const auto it = slot_of_dart_.find(&*g); it != slot_of_dart_.end()) {
        slots_[static_cast<std::size_t>(it->second)] = Map::null_handle;
        slot_of_dart_.erase(it);
      }
    }
  }

  void install_split_hooks(EditSink& sink) {
    map_.template onsplit_functor<0>() = [&sink](auto& a, auto& b) { b.info() = sink.split(0, a.info()); };
    map_.template onsplit_functor<1>() = [&sink](auto& a, auto& b) { b.info() = sink.split(1, a.info()); };
    map_.template onsplit_functor<2>() = [&sink](auto& a, auto& b) { b.info() = sink.split(2, a.info()); };
    if constexpr (D == 3)
      map_.template onsplit_functor<3>() = [&sink](auto& a, auto& b) { b.info() = sink.split(3, a.info()); };
  }

  void remove_split_hooks() {
    map_.template onsplit_functor<0>().clear();
    map_.template onsplit_functor<1>().clear();
    map_.template onsplit_functor<2>().clear();
    if constexpr (D == 3) map_.template onsplit_functor<3>().clear();
  }

  Map map_;
  std::array<std::vector<Dart>, 4> dart_cache_;
  bool dart_cache_valid_ = false;
  EditSink* sink_ = nullptr;
  bool reoriented_ = false;
  std::vector<Dart> touched_;  // darts of the cells the local operations changed (and of their other sides)
  typename Map::size_type touched_mark_ = 0;
  std::vector<Dart> slots_;
  std::unordered_map<const void*, Slot> slot_of_dart_;  // the slot of each dart, by its address
  std::array<std::vector<Dart>, 4> dart_of_;
};

}  // namespace topocoll::detail
