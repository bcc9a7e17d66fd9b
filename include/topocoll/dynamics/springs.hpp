#pragma once
// The mass-spring model of Odell et al. (1981) and Nagpal (2001): every side edge
// and every face-diagonal fiber of the complex is a spring; every vertex a mass.
//
// For a spring (i, j): L = |pj - pi|, e = (pj - pi) / L, dL/dt = (vj - vi) . e,
// f = k (L0 - L) - mu dL/dt; the force on i is -f e and on j is +f e (a compressed
// spring pushes its ends apart). The paper's listing adds +f e to vertex i, which
// pulls a compressed spring further together: topocoll implements the physics, not
// the listing's sign (docs/dynamics.md).
//
// A spring of zero length has no direction: e is then taken along the relative
// velocity vj - vi, or, if that is zero too, along +x for the endpoint of smaller id
// (and -x for the other), so that forces stay finite and opposite.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "topocoll/complex/complex.hpp"

namespace topocoll {

/// Parameters shared by a class of springs, stored once.
struct SpringClass {
  double k = 10.0;  ///< stiffness (>= 0)
  double mu = 2.0;  ///< damping (>= 0)
};

/// What the springs are and where their parameters come from.
///
/// Rest lengths ramp in time: L0(t) = start + min(1, t / ramp_time) (end - start);
/// with ramp_time = 0 there is no ramp and L0 = start at all times. The rest
/// lengths of the sides are edge fields (float64) when a field name is given, else a
/// uniform value. A diagonal's rest length is the diagonal of the isosceles
/// trapezoid (a rectangle when all four are equal) whose sides have the rest lengths
/// of its 2-cell's edges: d^2 = l^2 + b1 b2, with legs l the pair of opposite sides of
/// closer lengths and b1, b2 the other pair. This is exact for the squares, rectangles
/// and isosceles trapezoids of Odell's and Nagpal's cells, and stores nothing per face.
/// Values that are equal over a whole class are stored once.
struct SpringModel {
  SpringClass sides;           ///< the 1-cells
  SpringClass diagonals;       ///< the two diagonal fibers of each quadrilateral 2-cell
  bool with_diagonals = true;  ///< false: the sides alone (a cube of 12 sides is a mechanism)

  std::string rest_start_field;  ///< edge field of the rest lengths at t = 0 ("": rest_start)
  double rest_start = 1.0;
  std::string rest_end_field;  ///< edge field of the rest lengths after the ramp ("": rest_end)
  double rest_end = 1.0;
  /// Duration of the ramp from start to end; 0: no ramp, the rest lengths stay at start.
  double ramp_time = 0.0;

  double mass = 1.0;             ///< uniform vertex mass, when the vertices lack `mass_field`
  std::string mass_field = "m";  ///< a float64 vertex field of masses, used if present
  double drag = 0.0;             ///< global viscous drag gamma: force -gamma v on every vertex (off)
  /// The scene changes the rest-length fields between steps (growth): each spring
  /// keeps its source (its edge, or its 2-cell for a diagonal; 8 bytes per spring)
  /// so that reload_rest_lengths re-reads the fields without recompiling.
  bool varying_rest_lengths = false;

  /// Throws ValueError naming the parameter at fault (negative or non-finite k, mu,
  /// rest lengths, mass, drag or ramp time).
  void validate() const;
};

/// The springs compiled into flat arrays for the kernels (rebuilt when the topology
/// changes). In each class (sides, diagonals) spring s joins owner[s] < other[s];
/// springs are sorted by (owner, other), so the springs a vertex owns are the
/// contiguous range [begin[v], begin[v+1]), and the springs it is the other end of
/// are listed in incoming[in_begin[v] .. in_begin[v+1]) by increasing owner.
///
/// The force kernel computes every spring once; each vertex sums the springs it
/// owns (sides then diagonals, by the other end's id), then subtracts those it is
/// the other end of (by owner's id): a fixed order, no atomics, and the same result
/// for any number of threads, bit for bit.
struct SpringNetwork {
  struct Class {
    std::int64_t springs = 0;
    std::vector<std::int64_t> begin;       ///< owned springs of v: [begin[v], begin[v+1])
    std::vector<Index> other;              ///< the higher end of each spring
    std::vector<Index> owner;              ///< the lower end of each spring
    std::vector<std::int64_t> in_begin;    ///< springs of which v is the higher end
    std::vector<Index> incoming;           ///< ... by spring id, in increasing owner order
    double start = 0, end = 0;             ///< rest lengths, when uniform over the class
    std::vector<double> start_of, end_of;  ///< per spring, when not (else empty)
    std::vector<Index> source;             ///< edge (sides) or 2-cell (diagonals); varying_rest_lengths only
  };
  std::uint64_t topology_version = 0;
  Index vertices = 0;
  std::array<Class, 2> classes;  ///< 0: sides, 1: diagonals
  /// Kernel scratch: the force of each spring on its owner (Dim rows per class).
  mutable std::array<std::vector<double>, 2> force;

  std::int64_t springs() const { return classes[0].springs + classes[1].springs; }
  std::size_t bytes() const;
};

/// Compiles the springs of `complex` under `model` (fields checked, ValueError if a
/// rest length is negative or not finite).
SpringNetwork compile_springs(const Complex& complex, const SpringModel& model);

/// Re-reads the rest lengths of every spring of `net` from the fields `model` names,
/// after a scene changed them (a network compiled with model.varying_rest_lengths,
/// for the complex's current topology; ValueError otherwise). Cost: O(springs), no
/// topology work.
void reload_rest_lengths(const Complex& complex, const SpringModel& model, SpringNetwork& net);

/// Writes into the edge field `field` (float64, created if needed) the current length
/// of every edge: a spring network at rest in its current shape.
void set_rest_lengths_to_current(Complex& complex, const std::string& field);

}  // namespace topocoll
