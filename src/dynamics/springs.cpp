#include "topocoll/dynamics/springs.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "core/check.hpp"
#include "dynamics/spring_rows.hpp"

namespace topocoll {

using detail::Block;
using detail::block_bits;
using detail::block_vertices;
using detail::diagonal_springs_of;
using detail::in_row_order;
using detail::quad_diagonal;
using detail::RestLengths;
using detail::rows_in_block;
using detail::side_spring;
using detail::Spring;

namespace {
void non_negative(double value, const char* what) {
  TC_REQUIRE(std::isfinite(value) && value >= 0, ValueError,
             "spring model: " << what << " = " << value << " must be finite and >= 0");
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
    for (const Block& b : c.blocks)
      total += (b.begin.capacity() + b.in_begin.capacity() + b.in_slot.capacity()) * 4 +
               (b.other.capacity() + b.source.capacity() + b.in_owner.capacity()) * sizeof(Index) +
               (b.start_of.capacity() + b.end_of.capacity() + b.force.capacity()) * 8 +
               b.force32.capacity() * 4;
  return total;
}

namespace {

/// Where each vertex's row starts when the springs are grouped by `end` (a: the
/// rows they own, b: the rows they are the higher end of): counts, prefix-summed.
std::vector<std::size_t> row_starts(const std::vector<Spring>& list, std::size_t vertices,
                                    Index Spring::* end) {
  std::vector<std::size_t> start(vertices + 1, 0);
  for (const Spring& sp : list) ++start[static_cast<std::size_t>(sp.*end) + 1];
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
  return start;
}

/// A class of springs, sorted by (owner, other, source), laid out in blocks.
SpringNetwork::Class compile_class(std::vector<Spring>& list, std::size_t vertices) {
  std::stable_sort(list.begin(), list.end(), in_row_order);
  SpringNetwork::Class cls;
  cls.springs = static_cast<std::int64_t>(list.size());
  if (!list.empty()) {
    cls.start = list[0].start;
    cls.end = list[0].end;
  }
  for (const Spring& sp : list) {
    cls.uniform_start = cls.uniform_start && sp.start == cls.start;
    cls.uniform_end = cls.uniform_end && sp.end == cls.end;
  }
  const std::size_t blocks = (vertices + block_vertices - 1) / block_vertices;
  cls.blocks.resize(blocks);
  // Owned rows: contiguous runs of the sorted list.
  const std::vector<std::size_t> row_start = row_starts(list, vertices, &Spring::a);
  for (std::size_t b = 0; b < blocks; ++b) {
    Block& B = cls.blocks[b];
    const std::size_t first = b * block_vertices, rows = rows_in_block(b, vertices);
    const std::size_t s0 = row_start[first];
    for (std::size_t r = 0; r <= rows; ++r)
      B.begin.push_back(static_cast<std::uint32_t>(row_start[first + r] - s0));
    for (std::size_t s = s0; s < row_start[first + rows]; ++s) {
      B.other.push_back(list[s].b);
      B.source.push_back(list[s].source);
      if (!cls.uniform_start) B.start_of.push_back(list[s].start);
      if (!cls.uniform_end) B.end_of.push_back(list[s].end);
    }
  }
  // Incoming rows: the springs in sorted order come by increasing owner for each higher end.
  const std::vector<std::size_t> in_start = row_starts(list, vertices, &Spring::b);
  for (std::size_t b = 0; b < blocks; ++b) {
    Block& B = cls.blocks[b];
    const std::size_t first = b * block_vertices, rows = rows_in_block(b, vertices);
    for (std::size_t r = 0; r <= rows; ++r)
      B.in_begin.push_back(static_cast<std::uint32_t>(in_start[first + r] - in_start[first]));
    B.in_owner.resize(in_start[first + rows] - in_start[first]);
    B.in_slot.resize(B.in_owner.size());
  }
  std::vector<std::size_t> cursor(in_start.begin(), in_start.end() - 1);
  for (std::size_t s = 0; s < list.size(); ++s) {
    const auto w = static_cast<std::size_t>(list[s].b);
    Block& B = cls.blocks[w >> block_bits];
    const std::size_t q = cursor[w]++ - in_start[w & ~(block_vertices - 1)];
    B.in_owner[q] = list[s].a;
    B.in_slot[q] = static_cast<std::uint32_t>(
        s - row_start[static_cast<std::size_t>(list[s].a) & ~(block_vertices - 1)]);
  }
  return cls;
}

}  // namespace

SpringNetwork compile_springs(const Complex& complex, const SpringModel& model) {
  model.validate();
  auto view = complex.view();
  const auto n0 = static_cast<std::size_t>(view->count(0));
  const RestLengths rest(complex, model);
  // Every spring once: sides, then the two diagonals of each quad.
  std::vector<Spring> springs[2];
  const Csr& edges = view->faces(1);
  springs[0].reserve(edges.rows());
  for (std::size_t e = 0; e < edges.rows(); ++e)
    if (auto sp = side_spring(edges.row(e)[0], edges.row(e)[1], e, rest)) springs[0].push_back(*sp);
  if (model.with_diagonals && view->dimension() >= 2) {
    const Csr& loops = view->loops();
    const Csr& face_edges = view->faces(2);
    springs[1].reserve(2 * loops.rows());
    for (std::size_t f = 0; f < loops.rows(); ++f)
      diagonal_springs_of(loops.row(f), face_edges.row(f), f, rest,
                          [&](const Spring& sp) { springs[1].push_back(sp); });
  }
  SpringNetwork net;
  net.topology_version = view->topology_version();
  net.vertices = static_cast<Index>(n0);
  for (std::size_t c = 0; c < 2; ++c) {
    net.classes[c] = compile_class(springs[c], n0);
    std::vector<Spring>().swap(springs[c]);
  }
  net.view = std::move(view);
  return net;
}

void reload_rest_lengths(const Complex& complex, const SpringModel& model, SpringNetwork& net) {
  TC_REQUIRE(model.varying_rest_lengths, ValueError,
             "reload_rest_lengths: the springs were compiled without varying_rest_lengths");
  auto view = complex.view();
  TC_REQUIRE(net.topology_version == view->topology_version(), ValueError,
             "reload_rest_lengths: the springs are of topology version "
                 << net.topology_version << ", the complex is at " << view->topology_version());
  const RestLengths rest(complex, model);
  for (std::size_t c = 0; c < 2; ++c) {
    SpringNetwork::Class& cls = net.classes[c];
    // Per spring from now on: the fields may no longer be uniform.
    cls.uniform_start = cls.uniform_end = false;
    for (Block& B : cls.blocks) {
      const std::size_t m = B.springs();
      B.start_of.resize(m);
      B.end_of.resize(m);
      for (std::size_t s = 0; s < m; ++s) {
        const auto x = static_cast<std::size_t>(B.source[s]);
        if (c == 0) {
          B.start_of[s] = rest.start(x);
          B.end_of[s] = rest.end(x);
        } else {
          const auto es = view->faces_of(2, x);
          B.start_of[s] = quad_diagonal(es, [&](std::size_t e) { return rest.start(e); });
          B.end_of[s] = quad_diagonal(es, [&](std::size_t e) { return rest.end(e); });
        }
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
