#pragma once
// MapBackend: sewing a batch of boundary cells. A dry run over union-finds of the
// vertices and edges finds every problem of the batch before the map changes; it
// also fixes the darts to sew. Included only by map_backend_2/3.cpp.
#include "complex/map_backend.hpp"
#include "topocoll/complex/complex.hpp"

namespace topocoll::detail {

/// One pair of the batch, as its error messages name it.
template <int D>
struct MapBackend<D>::SewPairCheck {
  std::size_t p = 0;           // position in the batch
  std::size_t batch_size = 0;  // pairs in the batch
  Index a = 0, b = 0;          // the (D-1)-cells
  Index vertex_a = 0, vertex_b = 0;
  const char* what = D == 3 ? "2-cell" : "edge";
};

template <int D>
template <int i>
auto MapBackend<D>::find_dart(Index id) -> Dart {
  return cells<i>()[static_cast<std::size_t>(id)]->dart();
}

template <int D>
bool MapBackend<D>::connected(Dart from, Dart to) const {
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

/// D = 3: the darts of the two loops that sew<3> pairs, in order.
template <int D>
void MapBackend<D>::pair_2_cell_darts(const SewPairCheck& c, Dart da, Dart db, std::vector<Dart>& xs,
                                      std::vector<Dart>& ys) const {
  const std::vector<Dart> loop_a = loop(da), loop_b = loop(db);
  TC_REQUIRE(loop_a.size() == loop_b.size(), TopologyError,
             "Complex::sew: pair " << c.p << ": 2-cells " << c.a << " and " << c.b << " have "
                                   << loop_a.size() << " and " << loop_b.size() << " edges");
  // sew<3>(d1, d2) identifies the origin of d1 with the end of d2 and runs the
  // two loops in opposite directions.
  Dart d1 = Map::null_handle, d2 = Map::null_handle;
  for (Dart x : loop_a)
    if (vertex_id(x) == c.vertex_a) d1 = x;
  for (Dart y : loop_b)
    if (vertex_id(m().template beta<1>(y)) == c.vertex_b) d2 = y;
  TC_REQUIRE(d1 != Map::null_handle, ValueError,
             "Complex::sew: pair " << c.p << ": vertex " << c.vertex_a << " is not on 2-cell " << c.a);
  TC_REQUIRE(d2 != Map::null_handle, ValueError,
             "Complex::sew: pair " << c.p << ": vertex " << c.vertex_b << " is not on 2-cell " << c.b);
  for (Dart x = d1, y = d2; xs.size() < loop_a.size();
       x = m().template beta<1>(x), y = m().template beta<0>(y)) {
    xs.push_back(x);
    ys.push_back(y);
  }
}

/// D = 2: a boundary edge has one dart, whose direction its 2-cell fixes:
/// sew<2>(da, db) pairs the origin of da with the end of db. A pairing against
/// that direction turns db's component over (only when it is sewn alone and not
/// connected to da's), which changes db.
template <int D>
void MapBackend<D>::pair_edge_darts(const SewPairCheck& c, Dart da, Dart& db, std::vector<Dart>& xs,
                                    std::vector<Dart>& ys) {
  const Index a0 = vertex_id(da), a1 = vertex_id(map_.template beta<1>(da));
  const Index b0 = vertex_id(db), b1 = vertex_id(map_.template beta<1>(db));
  TC_REQUIRE(c.vertex_a == a0 || c.vertex_a == a1, ValueError,
             "Complex::sew: pair " << c.p << ": vertex " << c.vertex_a << " is not on edge " << c.a);
  TC_REQUIRE(c.vertex_b == b0 || c.vertex_b == b1, ValueError,
             "Complex::sew: pair " << c.p << ": vertex " << c.vertex_b << " is not on edge " << c.b);
  const bool fits = (c.vertex_a == a0 && c.vertex_b == b1) || (c.vertex_a == a1 && c.vertex_b == b0);
  if (!fits) {
    TC_REQUIRE(c.batch_size == 1 && !connected(da, db), TopologyError,
               "Complex::sew: pair " << c.p << ": pairing vertex " << c.vertex_a << " with " << c.vertex_b
                                     << " glues edges " << c.a << " and " << c.b
                                     << " against the orientation of their component; the result would be "
                                        "non-orientable, which a combinatorial map cannot hold"
                                     << (c.batch_size > 1 ? " (a pair that needs its component turned over "
                                                            "must be sewn alone)"
                                                          : ""));
    reoriented_ = true;
    map_.reverse_orientation_connected_component(db);
    db = find_dart<D - 1>(c.b);
  }
  xs = {da};
  ys = {db};
}

/// Adds the identifications of sewing xs onto ys to the union-finds, after the
/// fold check: an edge pair already identified is fine; an edge identified with
/// another edge of the other cell would fold the gluing onto itself.
template <int D>
void MapBackend<D>::simulate_identification(const SewPairCheck& c, const std::vector<Dart>& xs,
                                            const std::vector<Dart>& ys, UnionFind& vertices,
                                            UnionFind& edges) const {
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const Index ex = edges.find(edge_id(xs[i])), ey = edges.find(edge_id(ys[i]));
    if (ex == ey) continue;
    for (std::size_t j = 0; j < xs.size(); ++j)
      TC_REQUIRE(j == i || (edges.find(edge_id(ys[j])) != ex && edges.find(edge_id(xs[j])) != ey),
                 TopologyError,
                 "Complex::sew: pair " << c.p << ": the pairing of " << c.what << "s " << c.a << " and "
                                       << c.b << " folds edge " << edge_id(xs[i])
                                       << " onto another edge of the same cells");
  }
  for (std::size_t i = 0; i < xs.size(); ++i) {
    edges.unite(edge_id(xs[i]), edge_id(ys[i]));
    vertices.unite(vertex_id(xs[i]), vertex_id(m().template beta<1>(ys[i])));
    vertices.unite(vertex_id(m().template beta<1>(xs[i])), vertex_id(ys[i]));
  }
}

/// Checks one pair against the map and the pairs before it; returns the darts to sew.
template <int D>
auto MapBackend<D>::plan_sew_pair(const SewPairCheck& c, std::vector<std::uint8_t>& used, UnionFind& vertices,
                                  UnionFind& edges) -> std::pair<Dart, Dart> {
  TC_REQUIRE(c.a != c.b, TopologyError,
             "Complex::sew: pair " << c.p << ": cannot sew " << c.what << " " << c.a << " onto itself");
  for (Index x : {c.a, c.b}) {
    TC_REQUIRE(!used[static_cast<std::size_t>(x)]++, TopologyError,
               "Complex::sew: pair " << c.p << ": " << c.what << " " << x << " is sewn twice in one batch");
  }
  Dart da = find_dart<D - 1>(c.a), db = find_dart<D - 1>(c.b);
  for (auto [id, d] : {std::pair{c.a, da}, std::pair{c.b, db}})
    TC_REQUIRE(map_.template is_free<D>(d), TopologyError,
               "Complex::sew: pair " << c.p << ": " << c.what << " " << id
                                     << " is not on the boundary (it already bounds two " << D << "-cells)");
  std::vector<Dart> xs, ys;  // the darts that sew<D> pairs, in order
  if constexpr (D == 3)
    pair_2_cell_darts(c, da, db, xs, ys);
  else
    pair_edge_darts(c, da, db, xs, ys);
  simulate_identification(c, xs, ys, vertices, edges);
  const Dart d1 = xs.front(), d2 = ys.front();
  TC_REQUIRE(map_.template is_sewable<D>(d1, d2), TopologyError,
             "Complex::sew: pair " << c.p << ": CGAL reports " << c.what << "s " << c.a << " and " << c.b
                                   << " as not sewable");
  return {d1, d2};
}

template <int D>
void MapBackend<D>::sew(std::span<const SewPair> pairs, EditSink& sink) {
  reoriented_ = false;
  const Counts n = counts();
  UnionFind vertices(static_cast<std::size_t>(n[0])), edges(static_cast<std::size_t>(n[1]));
  std::vector<std::uint8_t> used(static_cast<std::size_t>(n[D - 1]), 0);
  std::vector<std::pair<Dart, Dart>> plan;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    SewPairCheck c;
    c.p = p;
    c.batch_size = pairs.size();
    c.a = static_cast<Index>(pairs[p].a);
    c.b = static_cast<Index>(pairs[p].b);
    c.vertex_a = static_cast<Index>(pairs[p].vertex_a);
    c.vertex_b = static_cast<Index>(pairs[p].vertex_b);
    plan.push_back(plan_sew_pair(c, used, vertices, edges));
  }
  install_merge_hooks(sink);
  for (auto [d1, d2] : plan) map_.template sew<D>(d1, d2);
  remove_merge_hooks();
}

template <int D>
void MapBackend<D>::install_merge_hooks(EditSink& sink) {
  map_.template onmerge_functor<0>() = [&sink](auto& s, auto& a) { sink.merge(0, s.info(), a.info()); };
  map_.template onmerge_functor<1>() = [&sink](auto& s, auto& a) { sink.merge(1, s.info(), a.info()); };
  map_.template onmerge_functor<2>() = [&sink](auto& s, auto& a) { sink.merge(2, s.info(), a.info()); };
  if constexpr (D == 3)
    map_.template onmerge_functor<3>() = [&sink](auto& s, auto& a) { sink.merge(3, s.info(), a.info()); };
}

template <int D>
void MapBackend<D>::remove_merge_hooks() {
  map_.template onmerge_functor<0>().clear();
  map_.template onmerge_functor<1>().clear();
  map_.template onmerge_functor<2>().clear();
  if constexpr (D == 3) map_.template onmerge_functor<3>().clear();
}

}  // namespace topocoll::detail
