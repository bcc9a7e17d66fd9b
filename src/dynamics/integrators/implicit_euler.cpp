#include "dynamics/integrators/implicit_euler.hpp"

#include <Eigen/Core>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <cmath>

#include "core/check.hpp"
#include "dynamics/integrators/step.hpp"

namespace topocoll::detail {
class ImplicitMatrix;
}

namespace Eigen::internal {
// The operator looks like a sparse matrix to Eigen's solvers.
template <>
struct traits<topocoll::detail::ImplicitMatrix> : public traits<Eigen::SparseMatrix<double>> {};
}  // namespace Eigen::internal

namespace topocoll::detail {

/// The backward-Euler system matrix, applied without being formed.
class ImplicitMatrix : public Eigen::EigenBase<ImplicitMatrix> {
 public:
  using Scalar = double;
  using RealScalar = double;
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic, IsRowMajor = false };

  explicit ImplicitMatrix(const ImplicitOperator& op)
      : op_(op), size_(static_cast<Eigen::Index>(op.state.dim) * static_cast<Eigen::Index>(op.state.n)) {}
  Eigen::Index rows() const { return size_; }
  Eigen::Index cols() const { return size_; }

  template <class Rhs>
  Eigen::Product<ImplicitMatrix, Rhs, Eigen::AliasFreeProduct> operator*(
      const Eigen::MatrixBase<Rhs>& x) const {
    return Eigen::Product<ImplicitMatrix, Rhs, Eigen::AliasFreeProduct>(*this, x.derived());
  }

  /// dst += alpha A x. The contiguous copy of x and the product live in scratch
  /// kept across the CG iterations (two vectors of the system's size each).
  template <class Rhs, class Dest>
  void scale_and_add(const Rhs& x, Dest& dst, double alpha) const {
    x_.resize(size_);
    y_.resize(size_);
    x_ = x;
    op_.apply(x_.data(), y_.data());
    dst.noalias() += alpha * y_;
  }
  const ImplicitOperator& op() const { return op_; }

 private:
  const ImplicitOperator& op_;
  Eigen::Index size_;
  mutable Eigen::VectorXd x_, y_;
};

/// Jacobi preconditioning with the operator's exact diagonal.
class JacobiPreconditioner {
 public:
  using Scalar = double;
  JacobiPreconditioner() = default;
  template <class M>
  explicit JacobiPreconditioner(const M& m) {
    compute(m);
  }
  template <class M>
  JacobiPreconditioner& analyzePattern(const M&) {
    return *this;
  }
  template <class M>
  JacobiPreconditioner& factorize(const M& m) {
    return compute(m);
  }
  JacobiPreconditioner& compute(const ImplicitMatrix& m) {
    inverse_.resize(m.rows());
    m.op().diagonal(inverse_.data());
    inverse_ = inverse_.cwiseInverse();
    return *this;
  }
  template <class Rhs>
  Eigen::VectorXd solve(const Eigen::MatrixBase<Rhs>& b) const {
    return inverse_.cwiseProduct(b);
  }
  Eigen::ComputationInfo info() const { return Eigen::Success; }

 private:
  Eigen::VectorXd inverse_;
};

}  // namespace topocoll::detail

namespace Eigen::internal {
template <class Rhs>
struct generic_product_impl<topocoll::detail::ImplicitMatrix, Rhs, SparseShape, DenseShape, GemvProduct>
    : generic_product_impl_base<topocoll::detail::ImplicitMatrix, Rhs,
                                generic_product_impl<topocoll::detail::ImplicitMatrix, Rhs>> {
  using Scalar = typename Product<topocoll::detail::ImplicitMatrix, Rhs>::Scalar;
  template <class Dest>
  static void scaleAndAddTo(Dest& dst, const topocoll::detail::ImplicitMatrix& lhs, const Rhs& rhs,
                            const Scalar& alpha) {
    lhs.scale_and_add(rhs, dst, alpha);
  }
};
}  // namespace Eigen::internal

namespace topocoll::detail {

ImplicitSolve implicit_euler_solve(const SpringNetwork& net, const SpringModel& model, const StateRef& state,
                                   const MassRef& mass, double t1, const ImplicitEulerOptions& options,
                                   int threads, std::vector<double>& dv, ImplicitGeometry& geometry) {
  const std::size_t n = state.n;
  const auto size = static_cast<std::size_t>(state.dim) * n;
  ImplicitSolve result;
  // F0: the total force at (p0, v0) with the rest lengths of t1.
  std::vector<double> f(size);
  VectorRef out;
  for (int c = 0; c < state.dim; ++c)
    out.x[static_cast<std::size_t>(c)] = f.data() + static_cast<std::size_t>(c) * n;
  result.bad_vertex = accelerations(net, model, state, t1, mass, out, threads);
  if (result.bad_vertex >= 0) return result;
  ImplicitOperator op;
  op.net = &net;
  op.model = &model;
  op.state = state;
  op.mass = mass;
  op.dt = options.dt;
  op.t = t1;
  op.clamp = options.clamp_compression;
  op.threads = threads;
  op.geometry = &geometry;
  // rhs = dt F0 + dt^2 K v0
  Eigen::VectorXd v0(static_cast<Eigen::Index>(size)), Kv(static_cast<Eigen::Index>(size)),
      rhs(static_cast<Eigen::Index>(size));
  for (int c = 0; c < state.dim; ++c)
    for (std::size_t i = 0; i < n; ++i)
      v0[static_cast<Eigen::Index>(static_cast<std::size_t>(c) * n + i)] =
          state.v[static_cast<std::size_t>(c)][i];
  op.stiffness_times(v0.data(), Kv.data());
  const double dt = options.dt;
  for (int c = 0; c < state.dim; ++c)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(c) * n + i;
      rhs[static_cast<Eigen::Index>(k)] = dt * mass.of(i) * f[k] + dt * dt * Kv[static_cast<Eigen::Index>(k)];
    }
  op.prepare();  // the spring blocks every CG iteration reads
  ImplicitMatrix A(op);
  Eigen::ConjugateGradient<ImplicitMatrix, Eigen::Lower | Eigen::Upper, JacobiPreconditioner> cg;
  cg.setTolerance(options.cg_tolerance);
  cg.setMaxIterations(options.cg_max_iterations);
  cg.compute(A);
  Eigen::Map<Eigen::VectorXd> guess(dv.data(), static_cast<Eigen::Index>(size));
  const Eigen::VectorXd x = cg.solveWithGuess(rhs, Eigen::VectorXd(guess));
  guess = x;
  result.iterations = static_cast<int>(cg.iterations());
  result.residual = cg.error();
  return result;
}

void implicit_euler_step(StepContext& step) {
  MechanicsWorkspace& w = step.w;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(step.dim);
  const ImplicitEulerOptions& options = step.options.implicit_euler;
  const double dt = options.dt;
  const double t1 = static_cast<double>(step.steps + 1) * dt;
  const ImplicitSolve solve = implicit_euler_solve(w.net, step.model, w.current(step.dim), w.mass, t1,
                                                   options, w.threads, w.dv, w.implicit_geometry);
  if (solve.bad_vertex >= 0)
    non_finite(step.steps, step.time, solve.bad_vertex, w.current(step.dim), "the spring force",
               step.stability_hint());
  TC_REQUIRE(std::isfinite(solve.residual) && solve.residual <= options.cg_tolerance * 10, NumericalError,
             "Mechanics: step " << step.steps << " (t = " << step.time
                                << "): the conjugate-gradient solve of implicit_euler"
                                << " reached residual " << solve.residual << " after " << solve.iterations
                                << " iterations (cg_tolerance " << options.cg_tolerance
                                << ", cg_max_iterations " << options.cg_max_iterations << ")");
  step.solver_iterations += solve.iterations;
  step.finish(vertex_pass(n, w.threads, [&](std::size_t i) {
    bool ok = true;
    for (std::size_t c = 0; c < dims; ++c) {
      w.v[c][i] += w.dv[c * n + i];
      w.p[c][i] += dt * w.v[c][i];
      ok = ok & finite(w.p[c][i]) & finite(w.v[c][i]);
    }
    return ok;
  }));
  step.last_dt = dt;
  step.time = t1;
}

}  // namespace topocoll::detail
