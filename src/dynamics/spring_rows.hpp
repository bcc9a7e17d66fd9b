#pragma once
// What compiling and updating the springs share: a spring as built (its ends, rest
// lengths and source), the order of a vertex's rows, the rest lengths read from the
// fields (each edge checked as it is read), and the springs of an edge or a quad.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <string>

#include "core/check.hpp"
#include "topocoll/dynamics/springs.hpp"

namespace topocoll::detail {

/// The rest length of the diagonals of a quad whose sides rest at r[0..3] (side i
/// joins loop vertices i and i+1): the diagonal of the isosceles trapezoid they span.
inline double trapezoid_diagonal(const std::array<double, 4>& r) {
  const double d02 = std::abs(r[0] - r[2]), d13 = std::abs(r[1] - r[3]);
  // Legs: the pair of opposite sides closer to equal; bases: the other pair.
  const double legs = d02 <= d13 ? 0.5 * (r[0] + r[2]) : 0.5 * (r[1] + r[3]);
  const double base_product = d02 <= d13 ? r[1] * r[3] : r[0] * r[2];
  return std::sqrt(legs * legs + base_product);
}

using Block = SpringNetwork::Block;
constexpr std::size_t block_bits = SpringNetwork::block_bits;
constexpr std::size_t block_vertices = SpringNetwork::block_vertices;

/// A spring as compiled: its ends (owner < other once oriented), its rest lengths at
/// the start and the end of the ramp, and its source (edge, or 2-cell for a diagonal).
struct Spring {
  Index a, b;
  double start, end;
  Index source;
};

/// The order of a vertex's rows: by the other end, then by source. Springs of one
/// source with the same ends (a degenerate quad's two diagonals) are equal, so
/// their order does not change a sum.
inline bool in_row_order(const Spring& x, const Spring& y) {
  return x.a < y.a || (x.a == y.a && (x.b < y.b || (x.b == y.b && x.source < y.source)));
}

/// The rest lengths of the edges at the start and the end of the ramp: fields, or uniform values.
class RestLengths {
 public:
  RestLengths(const Complex& complex, const SpringModel& model)
      : start_(field(complex, model.rest_start_field, model.rest_start)),
        end_(model.ramp_time > 0 ? field(complex, model.rest_end_field, model.rest_end) : start_) {}

  double start(std::size_t e) const { return start_.read(e); }
  double end(std::size_t e) const { return end_.read(e); }
  bool from_fields() const { return start_.column != nullptr || end_.column != nullptr; }

 private:
  struct Field {
    const Column* column;  // null: uniform
    std::span<const double> values;
    double uniform;
    // Each edge is checked as it is read: an update reads a few, and must not scan them all.
    double read(std::size_t e) const {
      if (!column) return uniform;
      TC_REQUIRE(column->present(e), ValueError,
                 "spring model: the rest-length field '" << column->name() << "' is absent on edge " << e);
      const double x = values[e];
      TC_REQUIRE(std::isfinite(x) && x >= 0, ValueError,
                 "spring model: edge " << e << " has rest length " << column->name() << " = " << x
                                       << " (must be finite and >= 0)");
      return x;
    }
  };
  static Field field(const Complex& complex, const std::string& name, double uniform) {
    if (name.empty()) return {nullptr, {}, uniform};
    const Column& c = complex.fields(1).get(name, FieldType::float64());
    return {&c, c.values<const double>(), uniform};
  }
  Field start_, end_;
};

/// The diagonal rest length of a quad whose edges `es` (in loop order) rest at `rest`.
template <class Rest>
double quad_diagonal(std::span<const Index> es, Rest&& rest) {
  std::array<double, 4> sides;
  for (std::size_t i = 0; i < 4; ++i) sides[i] = rest(static_cast<std::size_t>(es[i]));
  return trapezoid_diagonal(sides);
}

/// The side spring of an edge with ends (a, b), oriented; none for a loop edge (no length to keep).
inline std::optional<Spring> side_spring(Index a, Index b, std::size_t e, const RestLengths& rest) {
  if (a == b) return std::nullopt;
  return Spring{std::min(a, b), std::max(a, b), rest.start(e), rest.end(e), static_cast<Index>(e)};
}

/// Calls take(spring) for the two diagonals of 2-cell f if it is a quadrilateral.
template <class Take>
void diagonal_springs_of(std::span<const Index> loop, std::span<const Index> edges, std::size_t f,
                         const RestLengths& rest, Take&& take) {
  if (loop.size() != 4) return;
  const double ds = quad_diagonal(edges, [&](std::size_t e) { return rest.start(e); });
  const double de = quad_diagonal(edges, [&](std::size_t e) { return rest.end(e); });
  for (std::size_t w = 0; w < 2; ++w)
    if (loop[w] != loop[w + 2])
      take(Spring{std::min(loop[w], loop[w + 2]), std::max(loop[w], loop[w + 2]), ds, de,
                  static_cast<Index>(f)});
}

/// The vertices of block b when there are `vertices` in all.
inline std::size_t rows_in_block(std::size_t b, std::size_t vertices) {
  return std::min(vertices, (b + 1) * block_vertices) - b * block_vertices;
}

}  // namespace topocoll::detail
