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
  /// The scene changes the rest-length fields between steps (growth):
  /// reload_rest_lengths re-reads them for every spring from its source (its edge,
  /// or its 2-cell for a diagonal) without recompiling. Otherwise a spring reads
  /// them when it is built (compile_springs, or update_springs for the springs it
  /// rebuilds).
  bool varying_rest_lengths = false;

  /// Throws ValueError naming the parameter at fault (negative or non-finite k, mu,
  /// rest lengths, mass, drag or ramp time).
  void validate() const;
};

/// The springs compiled for the kernels, kept in blocks of 512 vertices so that a
/// topology change rebuilds only the blocks of the vertices whose springs changed
/// (update_springs). In each class (sides, diagonals) spring s joins its owner, the
/// lower end, to `other`, the higher. A block lists the springs each of its vertices
/// owns, by (other, source): owned springs of local vertex r are [begin[r],
/// begin[r+1]). It also lists the springs each of its vertices is the higher end of,
/// by (owner, source), each as its owner and its slot in the owner's block.
///
/// The force kernel computes every spring once; each vertex sums the springs it
/// owns (sides then diagonals), then subtracts those it is the other end of: a fixed
/// order given by the ids alone, so the result is the same for any number of threads
/// and for a network updated in place or compiled afresh, bit for bit.
struct SpringNetwork {
  static constexpr std::size_t block_bits = 9;
  static constexpr std::size_t block_vertices = std::size_t{1} << block_bits;

  struct Block {
    std::vector<std::uint32_t> begin;      ///< owned springs of local vertex r: [begin[r], begin[r+1])
    std::vector<Index> other;              ///< the higher end of each owned spring
    std::vector<Index> source;             ///< its edge (sides) or 2-cell (diagonals)
    std::vector<double> start_of, end_of;  ///< its rest lengths, when not uniform over the class
    std::vector<std::uint32_t> in_begin;  ///< springs local vertex r is the higher end of: [in_begin[r], ...)
    std::vector<Index> in_owner;          ///< ... their owners, increasing
    std::vector<std::uint32_t> in_slot;   ///< ... and their slots in the owners' blocks
    /// Kernel scratch: the force of each owned spring on its owner (Dim rows), in
    /// the precision of the mechanics that runs (force32: float32 runs only).
    mutable std::vector<double> force;
    mutable std::vector<float> force32;

    std::size_t springs() const { return other.size(); }
  };
  struct Class {
    std::int64_t springs = 0;
    bool uniform_start = true, uniform_end = true;  ///< rest lengths equal over the class
    double start = 0, end = 0;                      ///< ... and then their values
    std::vector<Block> blocks;                      ///< vertices [b * 512, (b + 1) * 512)

    const Block& block_of(Index v) const { return blocks[static_cast<std::size_t>(v) >> block_bits]; }
    /// Calls f(owner, other, start, end, source) for every spring, by (owner, other, source).
    template <class F>
    void for_each_spring(F&& f) const {
      for (std::size_t b = 0; b < blocks.size(); ++b) {
        const Block& B = blocks[b];
        for (std::size_t r = 0; r + 1 < B.begin.size(); ++r)
          for (std::uint32_t s = B.begin[r]; s < B.begin[r + 1]; ++s)
            f(static_cast<Index>(b * block_vertices + r), B.other[s], uniform_start ? start : B.start_of[s],
              uniform_end ? end : B.end_of[s], B.source[s]);
      }
    }
  };
  std::uint64_t topology_version = 0;
  Index vertices = 0;
  std::array<Class, 2> classes;  ///< 0: sides, 1: diagonals
  /// The view the springs follow: update_springs revisits only what changed since.
  std::shared_ptr<const View> view;

  std::int64_t springs() const { return classes[0].springs + classes[1].springs; }
  std::size_t bytes() const;
};

/// Compiles the springs of `complex` under `model` (fields checked, ValueError if a
/// rest length is negative or not finite).
SpringNetwork compile_springs(const Complex& complex, const SpringModel& model);

/// What update_springs did.
struct SpringUpdate {
  bool recompiled = false;    ///< a full compile (no view to follow, or too much changed)
  std::int64_t vertices = 0;  ///< vertices whose springs were rebuilt (all on a recompile)
  std::int64_t blocks = 0;    ///< blocks of 512 vertices rebuilt, over both classes
};

/// Brings `net` to the complex's current topology. The springs of the vertices
/// around the cells that changed since net.view (an edge's ends, its rest length,
/// a 2-cell's loop or edges) are rebuilt, the blocks holding them replaced; every
/// other spring is kept. The result equals compile_springs of the current complex,
/// bit for bit in every kernel. Recompiles instead when more than a quarter of the
/// vertices changed, or the complex has at most 1024 vertices (a compile is cheaper). Cost: O(cells / 512) to
/// find the changes, plus O(springs of the rebuilt blocks). Rest lengths are read from the fields for the
/// rebuilt springs only (ValueError as compile_springs, `net` then unchanged).
SpringUpdate update_springs(const Complex& complex, const SpringModel& model, SpringNetwork& net);

/// Re-reads the rest lengths of every spring of `net` from the fields `model` names,
/// after a scene changed them (a network compiled with model.varying_rest_lengths,
/// for the complex's current topology; ValueError otherwise). Cost: O(springs), no
/// topology work.
void reload_rest_lengths(const Complex& complex, const SpringModel& model, SpringNetwork& net);

/// Writes into the edge field `field` (float64, created if needed) the current length
/// of every edge: a spring network at rest in its current shape.
void set_rest_lengths_to_current(Complex& complex, const std::string& field);

}  // namespace topocoll
