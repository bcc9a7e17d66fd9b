#include "topocoll/dynamics/springs.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include "core/check.hpp"

namespace topocoll {

namespace {
void non_negative(double value, const char* what) {
  TC_REQUIRE(std::isfinite(value) && value >= 0, ValueError,
             "spring model: " << what << " = " << value << " must be finite and >= 0");
}

/// The rest length of the diagonals of a quad whose sides rest at r[0..3] (side i
/// joins loop vertices i and i+1): the diagonal of the isosceles trapezoid they span.
double trapezoid_diagonal(const std::array<double, 4>& r) {
  const double d02 = std::abs(r[0] - r[2]), d13 = std::abs(r[1] - r[3]);
  // Legs: the pair of opposite sides closer to equal; bases: the other pair.
  const double legs = d02 <= d13 ? 0.5 * (r[0] + r[2]) : 0.5 * (r[1] + r[3]);
  const double base_product = d02 <= d13 ? r[1] * r[3] : r[0] * r[2];
  return std::sqrt(legs * legs + base_product);
}

}  // namespace

void SpringModel::validate() const {
  non_negative(sides.k, "k of the sides");
  non_negative(sides.mu, "mu of the sides");
  non_negative(diagonals.k, "k of the diagonals");
  non_negative(diagonals.mu, "mu of the diagonals");
  non_negative(rest_start, "rest_start");
  non_negative(rest_end, "rest_end");
  non_negative(ramp_time, "ramp_time");
  non_negative(drag, "drag");
  TC_REQUIRE(std::isfinite(mass) && mass > 0, ValueError,
             "spring model: mass = " << mass << " must be finite and > 0");
}

std::size_t SpringNetwork::bytes() const {
  std::size_t total = 0;
  for (const Class& c : classes)
    total += (c.begin.capacity() + c.in_begin.capacity()) * 8 +
             (c.other.capacity() + c.owner.capacity() + c.incoming.capacity()) * sizeof(Index) +
             (c.start_of.capacity() + c.end_of.capacity()) * 8 + c.source.capacity() * sizeof(Index);
  for (const auto& f : force) total += f.capacity() * 8;
  return total;
}

namespace {

/// A spring as compiled: its ends and its rest lengths at the start and the end of the ramp.
struct Spring {
  Index a, b;
  double start, end;
  Index source;  // its edge, or its 2-cell for a diagonal
};

/// The rest lengths of the edges: a field, or the uniform value.
std::vector<double> edge_rest_lengths(const Complex& complex, std::size_t edges, const std::string& field,
                                      double uniform) {
  std::vector<double> r(edges, uniform);
  if (field.empty()) return r;
  const Column& column = complex.fields(1).get(field, FieldType::float64());
  TC_REQUIRE(column.all_present() || column.count_present() == edges, ValueError,
             "spring model: the rest-length field '" << field << "' is absent on some edges");
  auto values = column.values<double>();
  for (std::size_t e = 0; e < edges; ++e) {
    TC_REQUIRE(std::isfinite(values[e]) && values[e] >= 0, ValueError,
               "spring model: edge " << e << " has rest length " << field << " = " << values[e]
                                     << " (must be finite and >= 0)");
    r[e] = values[e];
  }
  return r;
}

std::vector<Spring> side_springs(const Csr& edges, const std::vector<double>& start,
                                 const std::vector<double>& end) {
  std::vector<Spring> springs;
  springs.reserve(edges.rows());
  for (std::size_t e = 0; e < edges.rows(); ++e) {
    const Index a = edges.row(e)[0], b = edges.row(e)[1];
    if (a != b)
      springs.push_back(
          {a, b, start[e], end[e], static_cast<Index>(e)});  // a loop edge has no length to keep
  }
  return springs;
}

/// The diagonal rest length of a quad whose edges `es` (in loop order) rest at `r`.
double quad_diagonal(std::span<const Index> es, const std::vector<double>& r) {
  std::array<double, 4> sides;
  for (std::size_t i = 0; i < 4; ++i) sides[i] = r[static_cast<std::size_t>(es[i])];
  return trapezoid_diagonal(sides);
}

/// The two diagonals of each quadrilateral 2-cell, resting at the trapezoid diagonal of its sides.
std::vector<Spring> diagonal_springs(const View& view, const std::vector<double>& start,
                                     const std::vector<double>& end) {
  std::vector<Spring> springs;
  const Csr& loops = view.loops();
  const Csr& face_edges = view.faces(2);
  springs.reserve(2 * loops.rows());
  for (std::size_t f = 0; f < loops.rows(); ++f) {
    if (loops.row_size(f) != 4) continue;
    auto v = loops.row(f);
    auto es = face_edges.row(f);
    const double ds = quad_diagonal(es, start), de = quad_diagonal(es, end);
    const auto face = static_cast<Index>(f);
    if (v[0] != v[2]) springs.push_back({v[0], v[2], ds, de, face});
    if (v[1] != v[3]) springs.push_back({v[1], v[3], ds, de, face});
  }
  return springs;
}

/// Orients each spring owner < other and sorts them by (owner, other).
void sort_by_owner(std::vector<Spring>& list) {
  for (Spring& sp : list)
    if (sp.a > sp.b) std::swap(sp.a, sp.b);
  std::stable_sort(list.begin(), list.end(),
                   [](const Spring& x, const Spring& y) { return x.a < y.a || (x.a == y.a && x.b < y.b); });
}

/// The ends and rest lengths of each spring, and the count of springs each vertex owns
/// and is the other end of (prefix-summed into begin, in_begin). What is equal over the
/// class is stored once.
void store_springs(SpringNetwork::Class& cls, const std::vector<Spring>& list, std::size_t vertices,
                   bool keep_sources) {
  bool uniform_start = true, uniform_end = true;
  if (!list.empty()) {
    cls.start = list[0].start;
    cls.end = list[0].end;
  }
  for (const Spring& sp : list) {
    uniform_start = uniform_start && sp.start == cls.start;
    uniform_end = uniform_end && sp.end == cls.end;
  }
  const std::size_t m = list.size();
  cls.begin.assign(vertices + 1, 0);
  cls.in_begin.assign(vertices + 1, 0);
  cls.other.resize(m);
  cls.owner.resize(m);
  if (!uniform_start) cls.start_of.resize(m);
  if (!uniform_end) cls.end_of.resize(m);
  if (keep_sources) cls.source.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const Spring& sp = list[k];
    ++cls.begin[static_cast<std::size_t>(sp.a) + 1];
    ++cls.in_begin[static_cast<std::size_t>(sp.b) + 1];
    cls.owner[k] = sp.a;
    cls.other[k] = sp.b;
    if (!uniform_start) cls.start_of[k] = sp.start;
    if (!uniform_end) cls.end_of[k] = sp.end;
    if (keep_sources) cls.source[k] = sp.source;
  }
  for (std::size_t v = 0; v < vertices; ++v) {
    cls.begin[v + 1] += cls.begin[v];
    cls.in_begin[v + 1] += cls.in_begin[v];
  }
}

/// The springs each vertex is the other end of. Springs come by increasing owner, so
/// each incoming list is sorted by owner.
void list_incoming(SpringNetwork::Class& cls, const std::vector<Spring>& list) {
  const std::size_t m = list.size();
  cls.incoming.resize(m);
  std::vector<std::int64_t> cursor(cls.in_begin.begin(), cls.in_begin.end() - 1);
  for (std::size_t k = 0; k < m; ++k)
    cls.incoming[static_cast<std::size_t>(cursor[static_cast<std::size_t>(list[k].b)]++)] =
        static_cast<Index>(k);
}

SpringNetwork::Class compile_class(std::vector<Spring>& list, std::size_t vertices, bool keep_sources) {
  SpringNetwork::Class cls;
  sort_by_owner(list);
  cls.springs = static_cast<std::int64_t>(list.size());
  store_springs(cls, list, vertices, keep_sources);
  list_incoming(cls, list);
  return cls;
}

}  // namespace

SpringNetwork compile_springs(const Complex& complex, const SpringModel& model) {
  model.validate();
  auto view = complex.view();
  const auto n0 = static_cast<std::size_t>(view->count(0));
  const auto n1 = static_cast<std::size_t>(view->count(1));
  const std::vector<double> start = edge_rest_lengths(complex, n1, model.rest_start_field, model.rest_start);
  const std::vector<double> end =
      model.ramp_time > 0 ? edge_rest_lengths(complex, n1, model.rest_end_field, model.rest_end) : start;

  // Every spring once: sides, then the two diagonals of each quad.
  std::vector<Spring> springs[2];
  springs[0] = side_springs(view->faces(1), start, end);
  if (model.with_diagonals && view->dimension() >= 2) springs[1] = diagonal_springs(*view, start, end);

  SpringNetwork net;
  net.topology_version = view->topology_version();
  net.vertices = static_cast<Index>(n0);
  for (std::size_t c = 0; c < 2; ++c) {
    net.classes[c] = compile_class(springs[c], n0, model.varying_rest_lengths);
    std::vector<Spring>().swap(springs[c]);
  }
  return net;
}

void reload_rest_lengths(const Complex& complex, const SpringModel& model, SpringNetwork& net) {
  TC_REQUIRE(model.varying_rest_lengths, ValueError,
             "reload_rest_lengths: the springs were compiled without varying_rest_lengths (no sources kept)");
  auto view = complex.view();
  TC_REQUIRE(net.topology_version == view->topology_version(), ValueError,
             "reload_rest_lengths: the springs are of topology version "
                 << net.topology_version << ", the complex is at " << view->topology_version());
  const auto n1 = static_cast<std::size_t>(view->count(1));
  const std::vector<double> start = edge_rest_lengths(complex, n1, model.rest_start_field, model.rest_start);
  const std::vector<double> end =
      model.ramp_time > 0 ? edge_rest_lengths(complex, n1, model.rest_end_field, model.rest_end) : start;
  for (std::size_t c = 0; c < 2; ++c) {
    SpringNetwork::Class& cls = net.classes[c];
    const auto m = static_cast<std::size_t>(cls.springs);
    // Per spring from now on: the fields may no longer be uniform.
    cls.start_of.resize(m);
    cls.end_of.resize(m);
    for (std::size_t s = 0; s < m; ++s) {
      const auto x = cls.source[s];
      if (c == 0) {
        cls.start_of[s] = start[static_cast<std::size_t>(x)];
        cls.end_of[s] = end[static_cast<std::size_t>(x)];
      } else {
        const auto es = view->faces(2).row(static_cast<std::size_t>(x));
        cls.start_of[s] = quad_diagonal(es, start);
        cls.end_of[s] = quad_diagonal(es, end);
      }
    }
  }
}

void set_rest_lengths_to_current(Complex& complex, const std::string& field) {
  auto view = complex.view();
  const int E = complex.embedding_dimension();
  TC_REQUIRE(E >= 1, ValueError, "set_rest_lengths_to_current: the vertices have no positions");
  static const char* names[3] = {"px", "py", "pz"};
  std::array<std::span<const double>, 3> p;
  for (int k = 0; k < E; ++k) p[static_cast<std::size_t>(k)] = complex.field(0, names[k]).values<double>();
  auto r = complex.fields(1).add(field, FieldType::float64(), true).values<double>();
  const Csr& edges = view->faces(1);
  for (std::size_t e = 0; e < edges.rows(); ++e) {
    const auto a = static_cast<std::size_t>(edges.row(e)[0]), b = static_cast<std::size_t>(edges.row(e)[1]);
    double sum = 0;
    for (int k = 0; k < E; ++k) {
      const double d = p[static_cast<std::size_t>(k)][b] - p[static_cast<std::size_t>(k)][a];
      sum += d * d;
    }
    r[e] = std::sqrt(sum);
  }
  complex.fields(1).get(field).set_all_present();
}

}  // namespace topocoll
