// Dimension 1: vertices and edges, each edge with its two vertices. A CGAL 1-map
// gives every dart (edge) only its origin vertex, so the last vertex of an open
// sequence would have no dart; a graph holds sequences, rings and trees directly.
#include <algorithm>

#include "complex/backend.hpp"
#include "core/check.hpp"
#include "topocoll/complex/complex.hpp"
#include "view/view_access.hpp"

namespace topocoll::detail {

namespace {

class GraphBackend final : public Backend {
 public:
  explicit GraphBackend(const IncidenceData& in) {
    TC_REQUIRE(in.dimension == 1, ValueError, "graph backend: dimension must be 1, not " << in.dimension);
    TC_REQUIRE(in.vertices >= 0 && in.vertices < std::numeric_limits<Index>::max(), ValueError,
               "from_incidence: vertex count " << in.vertices << " is out of range");
    const Csr& e = in.faces[1];
    TC_REQUIRE(!e.offsets.empty() && e.offsets.back() == static_cast<std::int64_t>(e.indices.size()),
               ValueError, "from_incidence: faces[1] is not a valid CSR");
    vertex_count_ = static_cast<Index>(in.vertices);
    for (std::size_t i = 0; i < e.rows(); ++i) {
      TC_REQUIRE(e.row_size(i) == 2, ValueError,
                 "from_incidence: edge " << i << " lists " << e.row_size(i) << " vertices, not 2");
      auto r = e.row(i);
      for (Index v : r)
        TC_REQUIRE(v >= 0 && v < in.vertices, IndexError,
                   "from_incidence: edge " << i << " lists vertex " << v << ", out of range (there are "
                                           << in.vertices << ")");
      edges_.push_back({r[0], r[1], static_cast<Index>(i)});
    }
  }

  int dimension() const override { return 1; }
  Counts counts() const override { return {vertex_count_, static_cast<CellId>(edges_.size()), 0, 0}; }

  std::unique_ptr<View> snapshot(std::uint64_t version) const override {
    auto view = std::make_unique<View>(1, version);
    ViewAccess::set_counts(*view, counts());
    Csr& f = ViewAccess::faces(*view, 1);
    f.offsets.resize(edges_.size() + 1);
    f.indices.resize(2 * edges_.size());
    for (const Edge& e : edges_) {
      const auto i = static_cast<std::size_t>(e.id);
      f.indices[2 * i] = std::min(e.a, e.b);
      f.indices[2 * i + 1] = std::max(e.a, e.b);
      f.offsets[i + 1] = static_cast<std::int64_t>(2 * (i + 1));
    }
    ViewAccess::finish(*view);
    return view;
  }

  std::string validate() const override {
    for (const Edge& e : edges_)
      if (e.a < 0 || e.a >= vertex_count_ || e.b < 0 || e.b >= vertex_count_)
        return "edge " + std::to_string(e.id) + " has a vertex out of range";
    std::vector<std::uint8_t> seen(edges_.size(), 0);
    for (const Edge& e : edges_)
      if (e.id < 0 || static_cast<std::size_t>(e.id) >= edges_.size() ||
          seen[static_cast<std::size_t>(e.id)]++)
        return "edge ids are not dense and unique";
    return {};
  }

  std::unique_ptr<Backend> clone() const override { return std::make_unique<GraphBackend>(*this); }
  std::size_t memory_bytes() const override { return edges_.capacity() * sizeof(Edge); }

  void sew(std::span<const SewPair> pairs, EditSink& sink) override {
    const Index n = vertex_count_;
    std::vector<std::size_t> degree(static_cast<std::size_t>(n), 0);
    for (const Edge& e : edges_) {
      ++degree[static_cast<std::size_t>(e.a)];
      ++degree[static_cast<std::size_t>(e.b)];
    }
    std::vector<std::uint8_t> used(static_cast<std::size_t>(n), 0);
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const auto a = static_cast<Index>(pairs[p].a), b = static_cast<Index>(pairs[p].b);
      TC_REQUIRE(pairs[p].vertex_a == a && pairs[p].vertex_b == b, ValueError,
                 "Complex::sew: pair " << p
                                       << ": in a 1-complex the sewn cells are vertices; pass vertex_a = a "
                                          "and vertex_b = b");
      TC_REQUIRE(a != b, TopologyError,
                 "Complex::sew: pair " << p << ": cannot sew vertex " << a << " onto itself");
      for (Index v : {a, b}) {
        TC_REQUIRE(degree[static_cast<std::size_t>(v)] == 1, TopologyError,
                   "Complex::sew: pair " << p << ": vertex " << v << " is not on the boundary (it has "
                                         << degree[static_cast<std::size_t>(v)] << " edges, not 1)");
        TC_REQUIRE(!used[static_cast<std::size_t>(v)]++, TopologyError,
                   "Complex::sew: pair " << p << ": vertex " << v << " is sewn twice in one batch");
      }
    }
    for (const SewPair& pair : pairs) {
      const auto a = static_cast<Index>(pair.a), b = static_cast<Index>(pair.b);
      sink.merge(0, a, b);
      for (Edge& e : edges_) {
        if (e.a == b) e.a = a;
        if (e.b == b) e.b = a;
      }
      merged_.push_back(b);
    }
    std::sort(merged_.begin(), merged_.end());
  }

  bool id_alive(int d, Index id) const override {
    if (d == 1) return id >= 0 && static_cast<std::size_t>(id) < edges_.size();
    return d == 0 && id >= 0 && id < vertex_count_ && !std::binary_search(merged_.begin(), merged_.end(), id);
  }

  void move_ids(int d, std::span<const std::pair<Index, Index>> moves, CellId count) override {
    // A sew of a 1-complex already walks every edge; the renaming does too.
    if (d == 0) {
      std::vector<Index> to(static_cast<std::size_t>(vertex_count_));
      for (std::size_t v = 0; v < to.size(); ++v) to[v] = static_cast<Index>(v);
      for (const auto& [from, into] : moves) to[static_cast<std::size_t>(from)] = into;
      for (Edge& e : edges_) {
        e.a = to[static_cast<std::size_t>(e.a)];
        e.b = to[static_cast<std::size_t>(e.b)];
      }
      vertex_count_ = static_cast<Index>(count);
      merged_.clear();
    }
  }

 private:
  struct Edge {
    Index a, b, id;
  };

  Index vertex_count_ = 0;
  std::vector<Edge> edges_;
  std::vector<Index> merged_;
};

}  // namespace

std::unique_ptr<Backend> make_graph_backend(const IncidenceData& incidence) {
  return std::make_unique<GraphBackend>(incidence);
}

}  // namespace topocoll::detail
