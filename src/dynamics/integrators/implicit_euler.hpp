#pragma once
// Backward Euler for the mass-spring system, linearised as in Baraff & Witkin 1998:
//   (M - dt D - dt^2 K) dv = dt (F0 + dt K v0),  v1 = v0 + dv,  p1 = p0 + dt v1,
// with K = dF/dp (elastic, definiteness-clamped) and D = dF/dv (damping, drag), all
// at t1 = t0 + dt. One solve per step with Eigen's conjugate gradient on a
// matrix-free operator (the 3n x 3n matrix of a 10^6-cube sheet would take 3 GB).
#include <vector>

#include "dynamics/forces.hpp"
#include "topocoll/dynamics/integrators.hpp"

namespace topocoll::detail {

struct ImplicitSolve {
  int iterations = 0;
  double residual = 0;           ///< relative, as Eigen's CG reports it
  std::int64_t bad_vertex = -1;  ///< a vertex whose force at t1 is not finite
};

/// Fills `dv` (SoA, dim x n) with the velocity change of one step. `dv` comes in
/// with the previous step's change, the initial guess (a warm start). `geometry`
/// holds the operator's spring blocks, computed once and read by every iteration.
ImplicitSolve implicit_euler_solve(const SpringNetwork& net, const SpringModel& model, const StateRef& state,
                                   const MassRef& mass, double t1, const ImplicitEulerOptions& options,
                                   int threads, std::vector<double>& dv, ImplicitGeometry& geometry);

}  // namespace topocoll::detail
