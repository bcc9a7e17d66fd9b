#include "dynamics/forces.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/parallel.hpp"

namespace topocoll::detail {

double ramp_fraction(const SpringModel& model, double t) {
  if (model.ramp_time <= 0) return 0.0;
  return std::min(1.0, std::max(0.0, t / model.ramp_time));
}

namespace {

//// The spring seen from vertex i towards j: its direction e (unit), length L and the
/// rate dL/dt. A zero length takes e along the relative velocity, or along +-x
/// (`sign`: +1 when i < j).
template <int Dim> struct SpringGeometry {
  double e[Dim];
  double L, dL;
};

template <int Dim>
inline void geometry(const double (&d)[Dim], const double (&dv)[Dim], double sign, SpringGeometry<Dim>& g) {
  double L2 = 0, dv2 = 0;
  for (int c = 0; c < Dim; ++c) {
    L2 += d[c] * d[c];
    dv2 += dv[c] * dv[c];
  }
  const bool stretched = L2 > 0, moving = dv2 > 0;
  double w2 = stretched ? L2 : (moving ? dv2 : 1.0);
  const double norm = std::sqrt(w2);
  const double inv = 1.0 / norm;
  double dL = 0;
  for (int c = 0; c < Dim; ++c) {
    const double fallback = c == 0 ? sign : 0.0;
    const double w = stretched ? d[c] : (moving ? dv[c] : fallback);
    g.e[c] = w * inv;
    dL += dv[c] * g.e[c];
  }
  g.L = stretched ? norm : 0.0;
  g.dL = dL;
}

// Vertices are processed in chunks: for each spring class, one flat loop over all
// the chunk's incidences computes each incidence's force (no reduction, so it
// vectorises over long runs), then each vertex sums its own incidences in order.
constexpr std::size_t chunk_vertices = 256;

template <int Dim> struct ChunkScratch {
  std::vector<double> force;   // Dim rows of the chunk's incidences
  std::vector<double> staged;  // 2 Dim + 1 rows: the ends' differences and the fallback sign
  std::vector<double> total;  // Dim rows of the chunk's vertices
};

/// The arithmetic of incidence_forces on contiguous rows: a function of its own
/// whose every array is a separate restrict parameter, so that g++ vectorises it
/// without runtime alias checks (sqrt and divide four or eight at a time).
template <int Dim, bool VarStart, bool VarEnd>
__attribute__((noinline)) void staged_forces(std::size_t count, const double* __restrict dx, const double* __restrict dy,
                                             const double* __restrict dz, const double* __restrict wx,
                                             const double* __restrict wy, const double* __restrict wz,
                                             const double* __restrict sign, const double* __restrict start_of,
                                             const double* __restrict end_of, double* __restrict fx,
                                             double* __restrict fy, double* __restrict fz, double k, double mu,
                                             double r0, double r1, double frac) {
  for (std::size_t t = 0; t < count; ++t) {
    const double a0 = VarStart ? start_of[t] : r0;
    const double a1 = VarEnd ? end_of[t] : r1;
    const double L0 = a0 + frac * (a1 - a0);
    double d[Dim], dv[Dim];
    d[0] = dx[t];
    dv[0] = wx[t];
    if constexpr (Dim > 1) {
      d[1] = dy[t];
      dv[1] = wy[t];
    }
    if constexpr (Dim > 2) {
      d[2] = dz[t];
      dv[2] = wz[t];
    }
    SpringGeometry<Dim> g;
    geometry<Dim>(d, dv, sign[t], g);
    const double f = k * (L0 - g.L) - mu * g.dL;
    fx[t] = -f * g.e[0];
    if constexpr (Dim > 1) fy[t] = -f * g.e[1];
    if constexpr (Dim > 2) fz[t] = -f * g.e[2];
  }
}

/// For the incidences of vertices [b, e) (starting at incidence qb): row c holds
/// p_c(other) - p_c(owner), row Dim + c the same for the velocities, row 2 Dim the
/// fallback sign (+1 when owner < other). Scalar loads, the owner's loaded once per
/// vertex: on this hardware a gather instruction per operand costs more.
template <int Dim>
__attribute__((noinline, optimize("no-tree-vectorize"))) void stage_differences(
    const std::int64_t* __restrict begin, std::size_t b, std::size_t e, const Index* __restrict other,
    const double* const* p, const double* const* v, double* const* row) {
  const double* __restrict P[Dim];
  const double* __restrict V[Dim];
  double* __restrict D[2 * Dim + 1];
  for (int c = 0; c < Dim; ++c) {
    P[c] = p[c];
    V[c] = v[c];
  }
  for (int r = 0; r < 2 * Dim + 1; ++r) D[r] = row[r];
  const auto qb = static_cast<std::size_t>(begin[b]);
  for (std::size_t i = b; i < e; ++i) {
    double pi[Dim], vi[Dim];
    for (int c = 0; c < Dim; ++c) {
      pi[c] = P[c][i];
      vi[c] = V[c][i];
    }
    const auto q1 = static_cast<std::size_t>(begin[i + 1]);
    for (auto q = static_cast<std::size_t>(begin[i]); q < q1; ++q) {
      const Index j = other[q];
      const std::size_t t = q - qb;
      for (int c = 0; c < Dim; ++c) {
        D[c][t] = P[c][j] - pi[c];
        D[Dim + c][t] = V[c][j] - vi[c];
      }
      D[2 * Dim][t] = static_cast<Index>(i) < j ? 1.0 : -1.0;
    }
  }
}

/// The force on each of its incidences of every vertex in [b, e), in SoA rows of
/// `force` (one row per component, one column per incidence from begin[b]).
/// Staged differences first, then the arithmetic on contiguous rows. Every incidence
/// gets the same operations whatever the chunking, so results do not depend on how
/// the work is cut.
template <int Dim, bool VarStart, bool VarEnd>
void incidence_forces(const SpringNetwork::Class& C, std::size_t b, std::size_t e, const StateRef& s,
                      double* __restrict force, double* __restrict staged, double k, double mu, double frac) {
  const auto qb = static_cast<std::size_t>(C.begin[b]);
  const std::size_t count = static_cast<std::size_t>(C.begin[e]) - qb;
  double* row[2 * Dim + 1];
  for (int r = 0; r < 2 * Dim + 1; ++r) row[r] = staged + static_cast<std::size_t>(r) * count;
  stage_differences<Dim>(C.begin.data(), b, e, C.other.data(), s.p.data(), s.v.data(), row);
  staged_forces<Dim, VarStart, VarEnd>(count, row[0], Dim > 1 ? row[1] : nullptr, Dim > 2 ? row[2] : nullptr, row[Dim],
                                       Dim > 1 ? row[Dim + 1] : nullptr, Dim > 2 ? row[Dim + 2] : nullptr, row[2 * Dim],
                                       VarStart ? C.start_of.data() + qb : nullptr,
                                       VarEnd ? C.end_of.data() + qb : nullptr, force,
                                       Dim > 1 ? force + count : nullptr, Dim > 2 ? force + 2 * count : nullptr, k, mu,
                                       C.start, C.end, frac);
}

template <int Dim, bool VarStart, bool VarEnd>
void class_forces(const SpringNetwork::Class& C, const SpringClass& params, double frac, const StateRef& s,
                  std::size_t b, std::size_t e, ChunkScratch<Dim>& w) {
  const auto qb = static_cast<std::size_t>(C.begin[b]);
  const std::size_t count = static_cast<std::size_t>(C.begin[e]) - qb;
  if (w.force.size() < Dim * count) w.force.resize(Dim * count);
  if (w.staged.size() < (2 * Dim + 1) * count) w.staged.resize((2 * Dim + 1) * count);
  incidence_forces<Dim, VarStart, VarEnd>(C, b, e, s, w.force.data(), w.staged.data(), params.k, params.mu, frac);
  // Each vertex sums its own incidences, in order.
  const double* force = w.force.data();
  for (std::size_t i = b; i < e; ++i) {
    double acc[Dim];
    for (int c = 0; c < Dim; ++c) acc[c] = w.total[static_cast<std::size_t>(c) * chunk_vertices + (i - b)];
    const auto q1 = static_cast<std::size_t>(C.begin[i + 1]) - qb;
    for (auto t = static_cast<std::size_t>(C.begin[i]) - qb; t < q1; ++t)
      for (int c = 0; c < Dim; ++c) acc[c] += force[static_cast<std::size_t>(c) * count + t];
    for (int c = 0; c < Dim; ++c) w.total[static_cast<std::size_t>(c) * chunk_vertices + (i - b)] = acc[c];
  }
}

template <int Dim, bool VarStart0, bool VarEnd0, bool VarStart1, bool VarEnd1>
std::int64_t acceleration_range(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double frac,
                                const MassRef& mass, VectorRef out, std::size_t begin, std::size_t end) {
  thread_local ChunkScratch<Dim> w;
  w.total.resize(Dim * chunk_vertices);
  std::int64_t bad = -1;
  for (std::size_t b = begin; b < end; b += chunk_vertices) {
    const std::size_t e = std::min(end, b + chunk_vertices);
    std::fill(w.total.begin(), w.total.end(), 0.0);
    class_forces<Dim, VarStart0, VarEnd0>(net.classes[0], model.sides, frac, s, b, e, w);
    class_forces<Dim, VarStart1, VarEnd1>(net.classes[1], model.diagonals, frac, s, b, e, w);
    for (std::size_t i = b; i < e; ++i) {
      const double m = mass.of(i);
      for (int c = 0; c < Dim; ++c) {
        const double F = w.total[static_cast<std::size_t>(c) * chunk_vertices + (i - b)];
        const double a = (F - model.drag * s.v[static_cast<std::size_t>(c)][i]) / m;
        out.x[static_cast<std::size_t>(c)][i] = a;
        if (!std::isfinite(a) && bad < 0) bad = static_cast<std::int64_t>(i);
      }
    }
  }
  return bad;
}

template <int Dim, bool... Var>
std::int64_t accelerations_t(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double t,
                             const MassRef& mass, VectorRef out, int threads) {
  const double frac = ramp_fraction(model, t);
  const std::size_t blocks = (s.n + parallel_block - 1) / parallel_block;
  std::vector<std::int64_t> first_bad(std::max<std::size_t>(blocks, 1), -1);
  parallel_blocks(s.n, threads, [&](std::size_t b, std::size_t e) {
    first_bad[b / parallel_block] = acceleration_range<Dim, Var...>(net, model, s, frac, mass, out, b, e);
  });
  for (std::int64_t x : first_bad)
    if (x >= 0) return x;
  return -1;
}

/// Picks the kernel for the storage of the rest lengths (uniform or per incidence).
template <int Dim, bool... Chosen>
std::int64_t dispatch_rest(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double t,
                           const MassRef& mass, VectorRef out, int threads) {
  constexpr std::size_t k = sizeof...(Chosen);
  if constexpr (k == 4) {
    return accelerations_t<Dim, Chosen...>(net, model, s, t, mass, out, threads);
  } else {
    const SpringNetwork::Class& C = net.classes[k / 2];
    const bool per_incidence = (k % 2 == 0) ? !C.start_of.empty() : !C.end_of.empty();
    return per_incidence ? dispatch_rest<Dim, Chosen..., true>(net, model, s, t, mass, out, threads)
                         : dispatch_rest<Dim, Chosen..., false>(net, model, s, t, mass, out, threads);
  }
}

/// Calls visit(i, j, k, mu, L0, geometry) for every incidence of vertices [begin, end).
template <int Dim, class Visit>
void for_each_incidence(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double frac,
                        std::size_t begin, std::size_t end, Visit&& visit) {
  for (int cls = 0; cls < 2; ++cls) {
    const SpringNetwork::Class& C = net.classes[static_cast<std::size_t>(cls)];
    const SpringClass& sc = cls == 0 ? model.sides : model.diagonals;
    const bool vs = !C.start_of.empty(), ve = !C.end_of.empty();
    for (std::size_t i = begin; i < end; ++i) {
      for (auto q = static_cast<std::size_t>(C.begin[i]); q < static_cast<std::size_t>(C.begin[i + 1]); ++q) {
        const auto j = static_cast<std::size_t>(C.other[q]);
        const double a0 = vs ? C.start_of[q] : C.start;
        const double a1 = ve ? C.end_of[q] : C.end;
        double d[Dim], dv[Dim];
        for (int c = 0; c < Dim; ++c) {
          d[c] = s.p[static_cast<std::size_t>(c)][j] - s.p[static_cast<std::size_t>(c)][i];
          dv[c] = s.v[static_cast<std::size_t>(c)][j] - s.v[static_cast<std::size_t>(c)][i];
        }
        SpringGeometry<Dim> g;
        geometry<Dim>(d, dv, i < j ? 1.0 : -1.0, g);
        visit(i, j, sc.k, sc.mu, a0 + frac * (a1 - a0), g);
      }
    }
  }
}

template <int Dim>
double potential_t(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double t, int threads) {
  const double frac = ramp_fraction(model, t);
  return parallel_sum(s.n, threads, 0.0, [&](std::size_t b, std::size_t e) {
    double sum = 0;
    for_each_incidence<Dim>(net, model, s, frac, b, e, [&](std::size_t i, std::size_t j, double k, double, double L0,
                                                          const SpringGeometry<Dim>& g) {
      if (j > i) sum += 0.5 * k * (g.L - L0) * (g.L - L0);  // each spring once
    });
    return sum;
  });
}

/// The operator y = ms M x + sum_springs B (x_i - x_j) with the block
/// B = ds mu e e^T + ks k (e e^T + c (I - e e^T)) = alpha e e^T + beta I,
/// c = 1 - L0 / L (clamped at 0 when asked). Drag adds ds gamma to the mass term.
struct Scales {
  double mass, damping, stiffness;
};

template <int Dim>
inline void block(double k, double mu, double L0, const SpringGeometry<Dim>& g, const Scales& sc, bool clamp,
                  double& alpha, double& beta) {
  double c = g.L > 0 ? 1.0 - L0 / g.L : 0.0;
  if (clamp) c = std::max(c, 0.0);
  alpha = sc.damping * mu + sc.stiffness * k * (1.0 - c);
  beta = sc.stiffness * k * c;
}

template <int Dim> void implicit_apply(const ImplicitOperator& op, const double* x, double* y, const Scales& sc) {
  const std::size_t n = op.state.n;
  const double frac = ramp_fraction(*op.model, op.t);
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double acc[Dim];
      const double m = sc.mass * op.mass.of(i) + sc.damping * op.model->drag;
      for (int c = 0; c < Dim; ++c) acc[c] = m * x[static_cast<std::size_t>(c) * n + i];
      for_each_incidence<Dim>(*op.net, *op.model, op.state, frac, i, i + 1,
                              [&](std::size_t, std::size_t j, double k, double mu, double L0, const SpringGeometry<Dim>& g) {
                                double alpha, beta;
                                block<Dim>(k, mu, L0, g, sc, op.clamp, alpha, beta);
                                double dx[Dim], along = 0;
                                for (int c = 0; c < Dim; ++c) {
                                  dx[c] = x[static_cast<std::size_t>(c) * n + i] - x[static_cast<std::size_t>(c) * n + j];
                                  along += dx[c] * g.e[c];
                                }
                                for (int c = 0; c < Dim; ++c) acc[c] += alpha * along * g.e[c] + beta * dx[c];
                              });
      for (int c = 0; c < Dim; ++c) y[static_cast<std::size_t>(c) * n + i] = acc[c];
    }
  });
}

template <int Dim> void implicit_diagonal(const ImplicitOperator& op, double* out) {
  const std::size_t n = op.state.n;
  const double frac = ramp_fraction(*op.model, op.t);
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double acc[Dim];
      const Scales sc{1.0, op.dt, op.dt * op.dt};
      for (int c = 0; c < Dim; ++c) acc[c] = op.mass.of(i) + op.dt * op.model->drag;
      for_each_incidence<Dim>(*op.net, *op.model, op.state, frac, i, i + 1,
                              [&](std::size_t, std::size_t, double k, double mu, double L0, const SpringGeometry<Dim>& g) {
                                double alpha, beta;
                                block<Dim>(k, mu, L0, g, sc, op.clamp, alpha, beta);
                                for (int c = 0; c < Dim; ++c) acc[c] += alpha * g.e[c] * g.e[c] + beta;
                              });
      for (int c = 0; c < Dim; ++c) out[static_cast<std::size_t>(c) * n + i] = acc[c];
    }
  });
}

}  // namespace

std::int64_t accelerations(const SpringNetwork& net, const SpringModel& model, const StateRef& state, double t,
                           const MassRef& mass, VectorRef out, int threads) {
  switch (state.dim) {
    case 1: return dispatch_rest<1>(net, model, state, t, mass, out, threads);
    case 2: return dispatch_rest<2>(net, model, state, t, mass, out, threads);
    default: return dispatch_rest<3>(net, model, state, t, mass, out, threads);
  }
}

double potential_energy(const SpringNetwork& net, const SpringModel& model, const StateRef& state, double t,
                        int threads) {
  switch (state.dim) {
    case 1: return potential_t<1>(net, model, state, t, threads);
    case 2: return potential_t<2>(net, model, state, t, threads);
    default: return potential_t<3>(net, model, state, t, threads);
  }
}

void ImplicitOperator::apply(const double* x, double* y) const {
  const Scales sc{1.0, dt, dt * dt};
  switch (state.dim) {
    case 1: implicit_apply<1>(*this, x, y, sc); break;
    case 2: implicit_apply<2>(*this, x, y, sc); break;
    default: implicit_apply<3>(*this, x, y, sc);
  }
}

void ImplicitOperator::stiffness_times(const double* x, double* y) const {
  // The elastic Jacobian: (K x)_i = -sum H (x_i - x_j).
  const Scales sc{0.0, 0.0, -1.0};
  switch (state.dim) {
    case 1: implicit_apply<1>(*this, x, y, sc); break;
    case 2: implicit_apply<2>(*this, x, y, sc); break;
    default: implicit_apply<3>(*this, x, y, sc);
  }
}

void ImplicitOperator::diagonal(double* d) const {
  switch (state.dim) {
    case 1: implicit_diagonal<1>(*this, d); break;
    case 2: implicit_diagonal<2>(*this, d); break;
    default: implicit_diagonal<3>(*this, d);
  }
}

}  // namespace topocoll::detail
