#pragma once
// The spring force kernel and the sums over springs, on flat arrays. Each vertex
// pulls its own forces from its incidence lists in a fixed order, so the result is
// the same for any number of threads, bit for bit.
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "topocoll/dynamics/springs.hpp"

namespace topocoll::detail {

/// Structure-of-arrays state: `dim` components of positions and velocities, in
/// precision T (the mechanics' float64 or float32).
template <class T>
struct StateRefT {
  int dim = 3;
  std::size_t n = 0;
  std::array<const T*, 3> p{}, v{};
};
using StateRef = StateRefT<double>;

struct MassRef {
  double uniform = 1.0;
  const double* per_vertex = nullptr;  // null: uniform
  double of(std::size_t i) const { return per_vertex ? per_vertex[i] : uniform; }
};

/// The check every kernel fuses into its pass over the vertices, so that a run stops
/// at the first non-finite value. Defining TOPOCOLL_UNCHECKED_KERNELS compiles it away:
/// only bench_guard_unchecked does, to measure what the check costs.
template <class T>
inline bool finite(T x) {
#ifdef TOPOCOLL_UNCHECKED_KERNELS
  (void)x;
  return true;
#else
  return std::isfinite(x);
#endif
}

/// Where a kernel writes: `dim` components.
template <class T>
struct VectorRefT {
  std::array<T*, 3> x{};
};
using VectorRef = VectorRefT<double>;

/// The ramp of the rest lengths at time t: min(1, t / ramp_time) (0 without a ramp).
double ramp_fraction(const SpringModel& model, double t);

/// a = (F_springs(p, v; L0(t)) - drag v) / m at every vertex. Returns the first
/// vertex whose acceleration is not finite, or -1.
std::int64_t accelerations(const SpringNetwork& net, const SpringModel& model, const StateRef& state,
                           double t, const MassRef& mass, VectorRef out, int threads);
/// The same in single precision: float arithmetic and sums, in the same order.
std::int64_t accelerations(const SpringNetwork& net, const SpringModel& model, const StateRefT<float>& state,
                           double t, const MassRef& mass, VectorRefT<float> out, int threads);

/// Sum over springs of k (L - L0(t))^2 / 2.
double potential_energy(const SpringNetwork& net, const SpringModel& model, const StateRef& state, double t,
                        int threads);

/// The spring blocks of the implicit operator at one state, computed once per step
/// and read by every conjugate-gradient iteration: per vertex, its incidences in the
/// operator's order (each spring seen from both ends), each as the other end j, the
/// coefficients alpha, beta of its block alpha e e^T + beta I, and e.
struct ImplicitGeometry {
  std::vector<std::size_t> begin;  ///< vertex i: incidences [begin[i], begin[i + 1])
  std::vector<Index> other;
  std::vector<double> alpha, beta;
  std::vector<double> e;  ///< dim per incidence
};

/// The matrix-free operator of the backward-Euler system (Baraff & Witkin):
/// y = M x + dt sum mu e e^T (x_i - x_j) + dt^2 sum H (x_i - x_j), with the spring
/// stiffness H = k (e e^T + c (I - e e^T)), c = 1 - L0/L (clamped at 0 if asked).
/// x and y are SoA vectors of dim x n. Also gives the diagonal of the operator.
struct ImplicitOperator {
  const SpringNetwork* net = nullptr;
  const SpringModel* model = nullptr;
  StateRef state;
  MassRef mass;
  double dt = 0, t = 0;
  bool clamp = true;
  int threads = 1;
  /// Where prepare() keeps the blocks (reused across steps); null: computed per apply.
  ImplicitGeometry* geometry = nullptr;
  bool prepared = false;
  /// Computes the blocks of apply() once, for the state as it is, into `geometry`.
  void prepare();
  void apply(const double* x, double* y) const;
  void diagonal(double* d) const;
  /// y = K x: the elastic stiffness (the Jacobian of the spring forces in the positions).
  void stiffness_times(const double* x, double* y) const;
};

}  // namespace topocoll::detail
