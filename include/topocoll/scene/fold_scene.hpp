#pragma once
// The flagship folding scene: a sheet of nx x ny cube cells (3D), or a row of nx
// Odell square cells (2D), curls by apical contraction until its free ends meet.
//
// Target "wedge" geometry: the sheet closes exactly into a ring after nx cells.
// theta = 2 pi / nx, R = nx a / (2 pi) (the basal radius), r_0 = R (basal, k = 0),
// r_1 = R - a (apical, k = 1); vertex (i, j, k) has the target position
// (r_k sin(i theta), j a, R - r_k cos(i theta)) (2D: drop the j a). The target rest
// length of every spring is its length there; rest lengths ramp linearly from the
// flat lengths over ramp_time. The scene stores one field beyond the mechanics
// state: the target rest length of each edge (edge field L0_target); the diagonals'
// targets follow from their faces' edges (springs.hpp). Faces and volumes carry no data.
#include <memory>
#include <utility>
#include <vector>

#include "topocoll/complex/complex.hpp"
#include "topocoll/dynamics/mechanics.hpp"

namespace topocoll {

struct FoldOptions {
  int dimension = 3;             ///< 3: sheet of cubes; 2: row of Odell squares
  CellId nx = 20;                ///< cells along the folding direction (>= 3)
  CellId ny = 2;                 ///< cells along the tube axis (3D only, >= 1)
  double a = 1.0;                ///< cell size
  double k = 10.0;               ///< stiffness of every spring
  double mu = 2.0;               ///< damping of every spring
  double m = 1.0;                ///< mass of every vertex
  double ramp_time = 50.0;       ///< T_ramp
  double epsilon = 0.05;         ///< closure threshold, in units of a
  double drag = 0.0;             ///< global viscous drag (off)
  IntegratorOptions integrator;  ///< default paper_euler with dt = 0.01
  int threads = 0;
  Precision precision = Precision::float64;  ///< of the mechanics state (float32: explicit integrators)
  void validate() const;
};

class FoldScene {
 public:
  explicit FoldScene(const FoldOptions& options);
  ~FoldScene();

  Complex& complex() { return *complex_; }
  const Complex& complex() const { return *complex_; }
  Mechanics& mechanics() { return *mechanics_; }
  const FoldOptions& options() const { return options_; }

  /// The largest distance between corresponding vertices of the two end faces
  /// (x = 0 and x = nx a of the flat sheet).
  double gap() const;
  bool closed() const { return gap() < options_.epsilon * options_.a; }
  /// Pairs (vertex at x = 0, vertex at x = nx a), by vertex id.
  const std::vector<std::pair<Index, Index>>& end_pairs() const { return end_pairs_; }

  /// Steps until the sheet has closed (the first step at whose end gap() < epsilon a)
  /// or max_steps; returns the closure step, or -1 if it did not close.
  std::int64_t run_until_closed(std::int64_t max_steps,
                                const std::function<void(const Mechanics&)>& progress = {},
                                std::int64_t every = 100);

  /// The target position of sheet vertex (i, j, k) (2D: j is ignored).
  std::array<double, 3> target(CellId i, CellId j, int k) const;

 private:
  FoldOptions options_;
  std::unique_ptr<Complex> complex_;
  std::unique_ptr<Mechanics> mechanics_;
  std::vector<std::pair<Index, Index>> end_pairs_;
};

}  // namespace topocoll
