#include "dynamics/forces.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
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
template <int Dim, class T = double>
struct SpringGeometry {
  T e[Dim];
  T L, dL;
};

template <int Dim, class T>
inline void geometry(const T (&d)[Dim], const T (&dv)[Dim], std::type_identity_t<T> sign,
                     SpringGeometry<Dim, T>& g) {
  T L2 = 0, dv2 = 0;
  for (int c = 0; c < Dim; ++c) {
    L2 += d[c] * d[c];
    dv2 += dv[c] * dv[c];
  }
  const bool stretched = L2 > 0, moving = dv2 > 0;
  const T w2 = stretched ? L2 : (moving ? dv2 : T(1));
  const T norm = std::sqrt(w2);
  const T inv = T(1) / norm;
  T dL = 0;
  for (int c = 0; c < Dim; ++c) {
    const T fallback = c == 0 ? sign : T(0);
    const T w = stretched ? d[c] : (moving ? dv[c] : fallback);
    g.e[c] = w * inv;
    dL += dv[c] * g.e[c];
  }
  g.L = stretched ? norm : T(0);
  g.dL = dL;
}

/// The arithmetic of the force kernel on contiguous rows: a function of its own
/// whose every array is a separate restrict parameter, so that g++ vectorises it
/// without runtime alias checks (sqrt and divide four at a time). Row t holds the
/// differences other - owner of spring t; the result is the force on the owner.
/// T is the precision of the state (the rest lengths are stored in double).
template <class T, int Dim, bool VarStart, bool VarEnd>
__attribute__((noinline)) void staged_forces(std::size_t count, const T* __restrict dx,
                                             const T* __restrict dy, const T* __restrict dz,
                                             const T* __restrict wx, const T* __restrict wy,
                                             const T* __restrict wz, const double* __restrict start_of,
                                             const double* __restrict end_of, T* __restrict fx,
                                             T* __restrict fy, T* __restrict fz, T k, T mu, T r0, T r1,
                                             T frac) {
  for (std::size_t t = 0; t < count; ++t) {
    const T a0 = VarStart ? static_cast<T>(start_of[t]) : r0;
    const T a1 = VarEnd ? static_cast<T>(end_of[t]) : r1;
    const T L0 = a0 + frac * (a1 - a0);
    T d[Dim], dv[Dim];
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
    SpringGeometry<Dim, T> g;
    geometry<Dim, T>(d, dv, 1, g);  // the owner has the smaller id
    const T f = k * (L0 - g.L) - mu * g.dL;
    fx[t] = -f * g.e[0];
    if constexpr (Dim > 1) fy[t] = -f * g.e[1];
    if constexpr (Dim > 2) fz[t] = -f * g.e[2];
  }
}

/// Row c of `rows`: p_c(other) - p_c(owner) for the springs owned by the local
/// vertices [b, e) of a block whose first vertex is `base`; row Dim + c the same for
/// the velocities. Scalar loads, the owner's once per vertex: on this hardware a
/// gather instruction per operand costs more.
template <class T, int Dim>
__attribute__((noinline, optimize("no-tree-vectorize"))) void stage_differences(
    const std::uint32_t* __restrict begin, std::size_t base, std::size_t b, std::size_t e,
    const Index* __restrict other, const T* const* p, const T* const* v, T* const* rows) {
  const T* __restrict P[Dim];
  const T* __restrict V[Dim];
  T* __restrict D[2 * Dim];
  for (int c = 0; c < Dim; ++c) {
    P[c] = p[c];
    V[c] = v[c];
    D[c] = rows[c];
    D[Dim + c] = rows[Dim + c];
  }
  const std::size_t s0 = begin[b];
  for (std::size_t r = b; r < e; ++r) {
    const std::size_t i = base + r;
    T pi[Dim], vi[Dim];
    for (int c = 0; c < Dim; ++c) {
      pi[c] = P[c][i];
      vi[c] = V[c][i];
    }
    for (std::size_t sp = begin[r]; sp < begin[r + 1]; ++sp) {
      const Index j = other[sp];
      for (int c = 0; c < Dim; ++c) {
        D[c][sp - s0] = P[c][j] - pi[c];
        D[Dim + c][sp - s0] = V[c][j] - vi[c];
      }
    }
  }
}

/// Phase 1: the force of every spring of block B (vertices from `base`) on its
/// owner, into the block's force rows (for the other end), and each owner's sum of
/// them added to `owned` (Dim rows over the vertices). Vertices go in runs small
/// enough that the staged rows stay in cache.
constexpr std::size_t run_vertices = 256;

template <class T, int Dim>
struct Staging {
  std::vector<T> rows;  // the staged differences
};

/// The block's force rows in precision T (the kernel's scratch).
template <class T>
std::vector<T>& force_rows(const SpringNetwork::Block& B) {
  if constexpr (std::is_same_v<T, float>)
    return B.force32;
  else
    return B.force;
}

template <class T, int Dim, bool VarStart, bool VarEnd>
void block_forces(const SpringNetwork::Class& C, const SpringNetwork::Block& B, std::size_t base,
                  const SpringClass& params, T frac, const StateRefT<T>& s, T* const* owned,
                  Staging<T, Dim>& w) {
  const std::size_t m = B.springs();
  std::vector<T>& force = force_rows<T>(B);
  if (force.size() != Dim * m) force.assign(Dim * m, T(0));
  const std::size_t rows_in_block = B.begin.size() - 1;
  for (std::size_t r = 0; r < rows_in_block; r += run_vertices) {
    const std::size_t re = std::min(rows_in_block, r + run_vertices);
    const std::size_t s0 = B.begin[r];
    const std::size_t count = B.begin[re] - s0;
    if (count == 0) continue;
    if (w.rows.size() < 2 * Dim * count) w.rows.resize(2 * Dim * count);
    T* rows[2 * Dim];
    for (int k = 0; k < 2 * Dim; ++k) rows[k] = w.rows.data() + static_cast<std::size_t>(k) * count;
    stage_differences<T, Dim>(B.begin.data(), base, r, re, B.other.data(), s.p.data(), s.v.data(), rows);
    T* f = force.data() + s0;
    staged_forces<T, Dim, VarStart, VarEnd>(
        count, rows[0], Dim > 1 ? rows[1] : nullptr, Dim > 2 ? rows[2] : nullptr, rows[Dim],
        Dim > 1 ? rows[Dim + 1] : nullptr, Dim > 2 ? rows[Dim + 2] : nullptr,
        VarStart ? B.start_of.data() + s0 : nullptr, VarEnd ? B.end_of.data() + s0 : nullptr, f,
        Dim > 1 ? f + m : nullptr, Dim > 2 ? f + 2 * m : nullptr, static_cast<T>(params.k),
        static_cast<T>(params.mu), static_cast<T>(C.start), static_cast<T>(C.end), frac);
    for (std::size_t q = r; q < re; ++q)
      for (int c = 0; c < Dim; ++c) {
        T sum = owned[c][base + q];
        const T* fc = force.data() + static_cast<std::size_t>(c) * m;
        for (std::size_t sp = B.begin[q]; sp < B.begin[q + 1]; ++sp) sum += fc[sp];
        owned[c][base + q] = sum;
      }
  }
}

/// The force rows of every block of a class, read by phase 2 without going through the blocks.
template <class T>
struct ForceRows {
  const T* rows;
  std::size_t springs;
};
template <class T>
using ForceTable = std::array<std::vector<ForceRows<T>>, 2>;

template <class T>
ForceTable<T> force_table(const SpringNetwork& net) {
  ForceTable<T> t;
  for (std::size_t k = 0; k < 2; ++k)
    for (const SpringNetwork::Block& B : net.classes[k].blocks)
      t[k].push_back({force_rows<T>(B).data(), B.springs()});
  return t;
}

/// Phase 2: each vertex of [b, e) takes the sum of its owned springs and subtracts,
/// The first vertex of [b, e) whose acceleration is not finite (looked for only in a
/// block that has one).
template <class T, int Dim>
std::int64_t first_non_finite(VectorRefT<T> out, std::size_t b, std::size_t e) {
  for (std::size_t i = b; i < e; ++i)
    for (int c = 0; c < Dim; ++c)
      if (!finite(out.x[static_cast<std::size_t>(c)][i])) return static_cast<std::int64_t>(i);
  return -1;
}

/// class by class, the forces of the springs it is the other end of, by increasing
/// owner; then the acceleration. The order does not depend on the cut into blocks.
template <class T, int Dim>
std::int64_t vertex_sums(const SpringNetwork& net, const ForceTable<T>& forces, const SpringModel& model,
                         const StateRefT<T>& s, const MassRef& mass, T* const* owned, VectorRefT<T> out,
                         std::size_t b, std::size_t e) {
  std::int64_t bad = -1;
  constexpr std::size_t bits = SpringNetwork::block_bits;
  for (std::size_t x = b >> bits; x << bits < e; ++x) {
    bool all_finite = true;
    // The block's incoming lists, read through plain pointers in the loop below.
    const std::uint32_t* in_begin[2];
    const Index* in_owner[2];
    const std::uint32_t* in_slot[2];
    for (std::size_t k = 0; k < 2; ++k) {
      const SpringNetwork::Block& B = net.classes[k].blocks[x];
      in_begin[k] = B.in_begin.data();
      in_owner[k] = B.in_owner.data();
      in_slot[k] = B.in_slot.data();
    }
    const std::size_t base = x << bits, end = std::min(e, base + SpringNetwork::block_vertices);
    for (std::size_t i = base; i < end; ++i) {
      T acc[Dim];
      for (int c = 0; c < Dim; ++c) acc[c] = owned[c][i];
      const std::size_t r = i - base;
      for (std::size_t k = 0; k < 2; ++k) {
        const ForceRows<T>* F = forces[k].data();
        for (std::uint32_t q = in_begin[k][r]; q < in_begin[k][r + 1]; ++q) {
          const ForceRows<T> U = F[static_cast<std::size_t>(in_owner[k][q]) >> bits];
          const std::size_t sp = in_slot[k][q];
          for (int c = 0; c < Dim; ++c) acc[c] -= U.rows[static_cast<std::size_t>(c) * U.springs + sp];
        }
      }
      const T mi = static_cast<T>(mass.of(i)), drag = static_cast<T>(model.drag);
      for (int c = 0; c < Dim; ++c) {
        const T a = (acc[c] - drag * s.v[static_cast<std::size_t>(c)][i]) / mi;
        out.x[static_cast<std::size_t>(c)][i] = a;
        all_finite = all_finite & finite(a);  // no branch: the check costs a compare
      }
    }
    if (!all_finite && bad < 0) bad = first_non_finite<T, Dim>(out, base, end);
  }
  return bad;
}

template <class T, int Dim, bool VarStart0, bool VarEnd0, bool VarStart1, bool VarEnd1>
std::int64_t accelerations_t(const SpringNetwork& net, const SpringModel& model, const StateRefT<T>& s,
                             double t, const MassRef& mass, VectorRefT<T> out, int threads) {
  const T frac = static_cast<T>(ramp_fraction(model, t));
  // The owned sums go straight into the output rows; phase 2 completes them.
  T* owned[Dim];
  for (int c = 0; c < Dim; ++c) owned[c] = out.x[static_cast<std::size_t>(c)];
  // The cut into parallel blocks falls on the network's blocks (4096 = 8 x 512).
  static_assert(parallel_block % SpringNetwork::block_vertices == 0);
  parallel_blocks(s.n, threads, [&](std::size_t b, std::size_t e) {
    thread_local Staging<T, Dim> w;
    for (int c = 0; c < Dim; ++c) std::fill(owned[c] + b, owned[c] + e, T(0));
    for (std::size_t x = b >> SpringNetwork::block_bits; x << SpringNetwork::block_bits < e; ++x) {
      const std::size_t base = x << SpringNetwork::block_bits;
      block_forces<T, Dim, VarStart0, VarEnd0>(net.classes[0], net.classes[0].blocks[x], base, model.sides,
                                               frac, s, owned, w);
      block_forces<T, Dim, VarStart1, VarEnd1>(net.classes[1], net.classes[1].blocks[x], base,
                                               model.diagonals, frac, s, owned, w);
    }
  });
  const ForceTable<T> forces = force_table<T>(net);  // after phase 1: the force rows are sized
  const std::size_t blocks = (s.n + parallel_block - 1) / parallel_block;
  std::vector<std::int64_t> first_bad(std::max<std::size_t>(blocks, 1), -1);
  parallel_blocks(s.n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t x = b; x < e; x += parallel_block)
      first_bad[x / parallel_block] =
          vertex_sums<T, Dim>(net, forces, model, s, mass, owned, out, x, std::min(e, x + parallel_block));
  });
  for (std::int64_t x : first_bad)
    if (x >= 0) return x;
  return -1;
}

/// Picks the kernel for the storage of the rest lengths (uniform or per incidence).
template <class T, int Dim, bool... Chosen>
std::int64_t dispatch_rest(const SpringNetwork& net, const SpringModel& model, const StateRefT<T>& s,
                           double t, const MassRef& mass, VectorRefT<T> out, int threads) {
  constexpr std::size_t k = sizeof...(Chosen);
  if constexpr (k == 4) {
    return accelerations_t<T, Dim, Chosen...>(net, model, s, t, mass, out, threads);
  } else {
    const SpringNetwork::Class& C = net.classes[k / 2];
    const bool per_incidence = (k % 2 == 0) ? !C.uniform_start : !C.uniform_end;
    return per_incidence ? dispatch_rest<T, Dim, Chosen..., true>(net, model, s, t, mass, out, threads)
                         : dispatch_rest<T, Dim, Chosen..., false>(net, model, s, t, mass, out, threads);
  }
}

/// Calls visit(i, j, k, mu, L0, geometry) for every spring of every vertex i of
/// [begin, end), seen from i: the incoming springs, then the owned ones.
template <int Dim, class Visit>
void for_each_incidence(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double frac,
                        std::size_t begin, std::size_t end, Visit&& visit) {
  for (int cls = 0; cls < 2; ++cls) {
    const SpringNetwork::Class& C = net.classes[static_cast<std::size_t>(cls)];
    const SpringClass& sc = cls == 0 ? model.sides : model.diagonals;
    auto one = [&](std::size_t i, const SpringNetwork::Block& B, std::size_t sp, std::size_t j) {
      const double a0 = C.uniform_start ? C.start : B.start_of[sp];
      const double a1 = C.uniform_end ? C.end : B.end_of[sp];
      double d[Dim], dv[Dim];
      for (int c = 0; c < Dim; ++c) {
        d[c] = s.p[static_cast<std::size_t>(c)][j] - s.p[static_cast<std::size_t>(c)][i];
        dv[c] = s.v[static_cast<std::size_t>(c)][j] - s.v[static_cast<std::size_t>(c)][i];
      }
      SpringGeometry<Dim> g;
      geometry<Dim>(d, dv, i < j ? 1.0 : -1.0, g);
      visit(i, j, sc.k, sc.mu, a0 + frac * (a1 - a0), g);
    };
    for (std::size_t i = begin; i < end; ++i) {
      const SpringNetwork::Block& B = C.blocks[i >> SpringNetwork::block_bits];
      const std::size_t r = i & (SpringNetwork::block_vertices - 1);
      for (std::uint32_t q = B.in_begin[r]; q < B.in_begin[r + 1]; ++q) {
        const Index u = B.in_owner[q];
        const SpringNetwork::Block& U = C.block_of(u);
        one(i, U, B.in_slot[q], static_cast<std::size_t>(u));
      }
      for (std::size_t sp = B.begin[r]; sp < B.begin[r + 1]; ++sp)
        one(i, B, sp, static_cast<std::size_t>(B.other[sp]));
    }
  }
}

template <int Dim>
double potential_t(const SpringNetwork& net, const SpringModel& model, const StateRef& s, double t,
                   int threads) {
  const double frac = ramp_fraction(model, t);
  return parallel_sum(s.n, threads, 0.0, [&](std::size_t b, std::size_t e) {
    double sum = 0;
    for_each_incidence<Dim>(
        net, model, s, frac, b, e,
        [&](std::size_t i, std::size_t j, double k, double, double L0, const SpringGeometry<Dim>& g) {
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

template <int Dim>
void implicit_apply(const ImplicitOperator& op, const double* x, double* y, const Scales& sc) {
  const std::size_t n = op.state.n;
  const double frac = ramp_fraction(*op.model, op.t);
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double acc[Dim];
      const double m = sc.mass * op.mass.of(i) + sc.damping * op.model->drag;
      for (int c = 0; c < Dim; ++c) acc[c] = m * x[static_cast<std::size_t>(c) * n + i];
      for_each_incidence<Dim>(
          *op.net, *op.model, op.state, frac, i, i + 1,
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

/// The incidences of every vertex, counted from the network's rows (the order of
/// for_each_incidence: per class, incoming then owned).
std::vector<std::size_t> incidence_offsets(const SpringNetwork& net, std::size_t n) {
  std::vector<std::size_t> begin(n + 1, 0);
  for (const SpringNetwork::Class& C : net.classes)
    for (std::size_t i = 0; i < n; ++i) {
      const SpringNetwork::Block& B = C.blocks[i >> SpringNetwork::block_bits];
      const std::size_t r = i & (SpringNetwork::block_vertices - 1);
      begin[i + 1] += (B.in_begin[r + 1] - B.in_begin[r]) + (B.begin[r + 1] - B.begin[r]);
    }
  for (std::size_t i = 0; i < n; ++i) begin[i + 1] += begin[i];
  return begin;
}

template <int Dim>
void implicit_prepare(const ImplicitOperator& op, ImplicitGeometry& g) {
  const std::size_t n = op.state.n;
  const double frac = ramp_fraction(*op.model, op.t);
  const Scales sc{1.0, op.dt, op.dt * op.dt};
  g.begin = incidence_offsets(*op.net, n);
  const std::size_t total = g.begin[n];
  g.other.resize(total);
  g.alpha.resize(total);
  g.beta.resize(total);
  g.e.resize(Dim * total);
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::size_t q = g.begin[i];
      for_each_incidence<Dim>(
          *op.net, *op.model, op.state, frac, i, i + 1,
          [&](std::size_t, std::size_t j, double k, double mu, double L0, const SpringGeometry<Dim>& sg) {
            block<Dim>(k, mu, L0, sg, sc, op.clamp, g.alpha[q], g.beta[q]);
            g.other[q] = static_cast<Index>(j);
            for (int c = 0; c < Dim; ++c) g.e[Dim * q + static_cast<std::size_t>(c)] = sg.e[c];
            ++q;
          });
    }
  });
}

/// y = A x from the prepared blocks: the arithmetic of implicit_apply, in its order.
template <int Dim>
void implicit_apply_prepared(const ImplicitOperator& op, const double* x, double* y) {
  const std::size_t n = op.state.n;
  const ImplicitGeometry& g = *op.geometry;
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double acc[Dim], xi[Dim];
      const double m = op.mass.of(i) + op.dt * op.model->drag;
      for (int c = 0; c < Dim; ++c) {
        xi[c] = x[static_cast<std::size_t>(c) * n + i];
        acc[c] = m * xi[c];
      }
      for (std::size_t q = g.begin[i]; q < g.begin[i + 1]; ++q) {
        const auto j = static_cast<std::size_t>(g.other[q]);
        const double* eq = g.e.data() + Dim * q;
        double dx[Dim], along = 0;
        for (int c = 0; c < Dim; ++c) {
          dx[c] = xi[c] - x[static_cast<std::size_t>(c) * n + j];
          along += dx[c] * eq[c];
        }
        for (int c = 0; c < Dim; ++c) acc[c] += g.alpha[q] * along * eq[c] + g.beta[q] * dx[c];
      }
      for (int c = 0; c < Dim; ++c) y[static_cast<std::size_t>(c) * n + i] = acc[c];
    }
  });
}

template <int Dim>
void implicit_diagonal(const ImplicitOperator& op, double* out) {
  const std::size_t n = op.state.n;
  const double frac = ramp_fraction(*op.model, op.t);
  parallel_blocks(n, op.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double acc[Dim];
      const Scales sc{1.0, op.dt, op.dt * op.dt};
      for (int c = 0; c < Dim; ++c) acc[c] = op.mass.of(i) + op.dt * op.model->drag;
      for_each_incidence<Dim>(
          *op.net, *op.model, op.state, frac, i, i + 1,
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

namespace {
template <class T>
std::int64_t accelerations_of(const SpringNetwork& net, const SpringModel& model, const StateRefT<T>& state,
                              double t, const MassRef& mass, VectorRefT<T> out, int threads) {
  switch (state.dim) {
    case 1:
      return dispatch_rest<T, 1>(net, model, state, t, mass, out, threads);
    case 2:
      return dispatch_rest<T, 2>(net, model, state, t, mass, out, threads);
    default:
      return dispatch_rest<T, 3>(net, model, state, t, mass, out, threads);
  }
}
}  // namespace

std::int64_t accelerations(const SpringNetwork& net, const SpringModel& model, const StateRef& state,
                           double t, const MassRef& mass, VectorRef out, int threads) {
  return accelerations_of<double>(net, model, state, t, mass, out, threads);
}

std::int64_t accelerations(const SpringNetwork& net, const SpringModel& model, const StateRefT<float>& state,
                           double t, const MassRef& mass, VectorRefT<float> out, int threads) {
  return accelerations_of<float>(net, model, state, t, mass, out, threads);
}

double potential_energy(const SpringNetwork& net, const SpringModel& model, const StateRef& state, double t,
                        int threads) {
  switch (state.dim) {
    case 1:
      return potential_t<1>(net, model, state, t, threads);
    case 2:
      return potential_t<2>(net, model, state, t, threads);
    default:
      return potential_t<3>(net, model, state, t, threads);
  }
}

void ImplicitOperator::prepare() {
  if (!geometry) return;
  prepared = true;
  switch (state.dim) {
    case 1:
      implicit_prepare<1>(*this, *geometry);
      break;
    case 2:
      implicit_prepare<2>(*this, *geometry);
      break;
    default:
      implicit_prepare<3>(*this, *geometry);
  }
}

void ImplicitOperator::apply(const double* x, double* y) const {
  if (prepared) {
    switch (state.dim) {
      case 1:
        return implicit_apply_prepared<1>(*this, x, y);
      case 2:
        return implicit_apply_prepared<2>(*this, x, y);
      default:
        return implicit_apply_prepared<3>(*this, x, y);
    }
  }
  const Scales sc{1.0, dt, dt * dt};
  switch (state.dim) {
    case 1:
      implicit_apply<1>(*this, x, y, sc);
      break;
    case 2:
      implicit_apply<2>(*this, x, y, sc);
      break;
    default:
      implicit_apply<3>(*this, x, y, sc);
  }
}

void ImplicitOperator::stiffness_times(const double* x, double* y) const {
  // The elastic Jacobian: (K x)_i = -sum H (x_i - x_j).
  const Scales sc{0.0, 0.0, -1.0};
  switch (state.dim) {
    case 1:
      implicit_apply<1>(*this, x, y, sc);
      break;
    case 2:
      implicit_apply<2>(*this, x, y, sc);
      break;
    default:
      implicit_apply<3>(*this, x, y, sc);
  }
}

void ImplicitOperator::diagonal(double* d) const {
  switch (state.dim) {
    case 1:
      implicit_diagonal<1>(*this, d);
      break;
    case 2:
      implicit_diagonal<2>(*this, d);
      break;
    default:
      implicit_diagonal<3>(*this, d);
  }
}

}  // namespace topocoll::detail
