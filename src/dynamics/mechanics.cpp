#include "topocoll/dynamics/mechanics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "dynamics/forces.hpp"
#include "dynamics/implicit_euler.hpp"

namespace topocoll {

namespace {
constexpr const char* position_names[3] = {"px", "py", "pz"};
constexpr const char* velocity_names[3] = {"vx", "vy", "vz"};
constexpr const char* acceleration_names[3] = {"ax", "ay", "az"};

bool carries_acceleration(Integrator i) {
  return i == Integrator::paper_euler || i == Integrator::verlet;
}

// Dormand-Prince 5(4): the nodes, the stages and the error weights (b - b*).
constexpr double dp_c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
constexpr double dp_a[7][6] = {
    {},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
constexpr double dp_e[7] = {71.0 / 57600,      0.0,        -71.0 / 16695, 71.0 / 1920,
                            -17253.0 / 339200, 22.0 / 525, -1.0 / 40};
}  // namespace

void MechanicsOptions::validate() const {
  springs.validate();
  integrator.validate();
  TC_REQUIRE(threads >= 0, ValueError,
             "mechanics options: threads = " << threads << " must be >= 0 (0: every core)");
}

struct Mechanics::Workspace {
  SpringNetwork net;
  bool compiled = false;
  int threads = 1;
  std::size_t n = 0;
  std::array<double*, 3> p{}, v{}, a{};
  detail::MassRef mass;
  // Scratch, SoA (component c of vertex i at c n + i).
  std::vector<double> acc, tmp_p, tmp_v, sum_p, sum_v, dv;
  std::array<std::vector<double>, 7> kp, kv;  // dopri5 stages
  bool verlet_primed = false;
  bool fsal = false;
  double next_dt = 0;

  detail::StateRef state(const double* const* pp, const double* const* vv, int dim) const {
    detail::StateRef s;
    s.dim = dim;
    s.n = n;
    for (int c = 0; c < dim; ++c) {
      s.p[static_cast<std::size_t>(c)] = pp[c];
      s.v[static_cast<std::size_t>(c)] = vv[c];
    }
    return s;
  }
  detail::StateRef current(int dim) const {
    const double* pp[3] = {p[0], p[1], p[2]};
    const double* vv[3] = {v[0], v[1], v[2]};
    return state(pp, vv, dim);
  }
  static detail::VectorRef soa(std::vector<double>& buffer, std::size_t n, int dim) {
    detail::VectorRef r;
    for (int c = 0; c < dim; ++c)
      r.x[static_cast<std::size_t>(c)] = buffer.data() + static_cast<std::size_t>(c) * n;
    return r;
  }
};

Mechanics::Mechanics(Complex& complex, MechanicsOptions options)
    : complex_(complex), options_(std::move(options)), work_(std::make_unique<Workspace>()) {
  options_.validate();
  dim_ = complex_.embedding_dimension();
  TC_REQUIRE(dim_ >= 1, ValueError, "Mechanics: the vertices have no positions (px, py, pz)");
  FieldTable& vertices = complex_.fields(0);
  for (int c = 0; c < dim_; ++c) vertices.get(position_names[c], FieldType::float64());
  for (int c = 0; c < dim_; ++c)
    if (!vertices.contains(velocity_names[c])) vertices.add(velocity_names[c], FieldType::float64(), true);
  if (carries_acceleration(options_.integrator.integrator))
    for (int c = 0; c < dim_; ++c)
      if (!vertices.contains(acceleration_names[c]))
        vertices.add(acceleration_names[c], FieldType::float64(), true);
  last_dt_ = options_.integrator.dt();
  work_->next_dt = options_.integrator.dt();
  refresh();
}

Mechanics::~Mechanics() = default;

const SpringNetwork& Mechanics::network() const {
  return work_->net;
}

double Mechanics::ramp(double t) const {
  return detail::ramp_fraction(options_.springs, t);
}

void Mechanics::refresh() {
  Workspace& w = *work_;
  if (!w.compiled || w.net.topology_version != complex_.topology_version()) {
    w.net = compile_springs(complex_, options_.springs);
    w.compiled = true;
    w.verlet_primed = false;
    w.fsal = false;
  }
  // Columns move to new storage when the topology changes: look them up each step.
  FieldTable& vertices = complex_.fields(0);
  w.n = vertices.rows();
  for (int c = 0; c < dim_; ++c) {
    const auto k = static_cast<std::size_t>(c);
    w.p[k] = vertices.get(position_names[c], FieldType::float64()).values<double>().data();
    w.v[k] = vertices.get(velocity_names[c], FieldType::float64()).values<double>().data();
    if (carries_acceleration(options_.integrator.integrator))
      w.a[k] = vertices.get(acceleration_names[c], FieldType::float64()).values<double>().data();
  }
  w.mass = detail::MassRef{options_.springs.mass, nullptr};
  if (const Column* m = vertices.find(options_.springs.mass_field)) {
    TC_REQUIRE(
        m->type() == FieldType::float64(), TypeError,
        "Mechanics: the mass field '" << m->name() << "' has type " << m->type().name() << ", not float64");
    w.mass.per_vertex = m->values<double>().data();
    for (std::size_t i = 0; i < w.n; ++i)
      TC_REQUIRE(std::isfinite(w.mass.per_vertex[i]) && w.mass.per_vertex[i] > 0 && m->present(i), ValueError,
                 "Mechanics: vertex " << i << " has mass " << w.mass.per_vertex[i]
                                      << " (must be present, finite, > 0)");
  }
  w.threads = detail::thread_count(options_.threads);
  const std::size_t size = static_cast<std::size_t>(dim_) * w.n;
  if (w.acc.size() != size) {
    w.acc.assign(size, 0.0);
    w.dv.assign(size, 0.0);
  }
}

namespace {

[[noreturn]] void non_finite(std::int64_t step, double time, std::int64_t vertex, const detail::StateRef& s,
                             const char* what) {
  std::ostringstream field;
  const auto i = static_cast<std::size_t>(vertex);
  const char* name = nullptr;
  for (int c = 0; c < s.dim && !name; ++c) {
    if (!std::isfinite(s.p[static_cast<std::size_t>(c)][i]))
      name = position_names[c];
    else if (!std::isfinite(s.v[static_cast<std::size_t>(c)][i]))
      name = velocity_names[c];
  }
  TC_FAIL(NumericalError, "Mechanics: step " << step << " (t = " << time << "): vertex " << vertex << ": "
                                             << (name ? std::string(name) + " is not finite"
                                                      : std::string(what) + " is not finite")
                                             << "; the run stops (a smaller dt or implicit_euler may help)");
}

/// A pass over the vertices that writes new values and reports the first vertex
/// whose values are not finite (-1 if none).
template <class Body>
std::int64_t vertex_pass(std::size_t n, int threads, Body&& body) {
  const std::size_t blocks = (n + detail::parallel_block - 1) / detail::parallel_block;
  std::vector<std::int64_t> bad(std::max<std::size_t>(blocks, 1), -1);
  detail::parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; s += detail::parallel_block) {
      std::int64_t first = -1;
      const std::size_t stop = std::min(e, s + detail::parallel_block);
      for (std::size_t i = s; i < stop; ++i)
        if (!body(i) && first < 0) first = static_cast<std::int64_t>(i);
      bad[s / detail::parallel_block] = first;
    }
  });
  for (std::int64_t x : bad)
    if (x >= 0) return x;
  return -1;
}

}  // namespace

void Mechanics::step() {
  refresh();
  Workspace& w = *work_;
  const int D = dim_;
  const std::size_t n = w.n;
  const int threads = w.threads;
  const SpringModel& model = options_.springs;
  const IntegratorOptions& io = options_.integrator;
  auto acc_ref = Workspace::soa(w.acc, n, D);
  auto A = [&](std::size_t c, std::size_t i) -> double& { return w.acc[c * n + i]; };
  auto forces = [&](const detail::StateRef& s, double t, detail::VectorRef out) {
    const std::int64_t bad = detail::accelerations(w.net, model, s, t, w.mass, out, threads);
    if (bad >= 0) non_finite(steps_, time_, bad, s, "the spring force");
  };
  auto finish = [&](std::int64_t bad) {
    if (bad >= 0) non_finite(steps_ + 1, time_ + last_dt_, bad, w.current(D), "the state");
  };
  const auto dims = static_cast<std::size_t>(D);

  switch (io.integrator) {
    case Integrator::paper_euler: {
      // The paper's listing: a_new = F(p, v)/m, then v += dt a_old, p += dt v_old, a = a_new.
      const double dt = io.explicit_options.dt;
      const double t = static_cast<double>(steps_) * dt;
      forces(w.current(D), t, acc_ref);
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          const double v_old = w.v[c][i];
          w.v[c][i] = v_old + dt * w.a[c][i];
          w.p[c][i] += dt * v_old;
          w.a[c][i] = A(c, i);
          ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
        }
        return ok;
      }));
      last_dt_ = dt;
      time_ = static_cast<double>(steps_ + 1) * dt;
      break;
    }
    case Integrator::euler:
    case Integrator::symplectic_euler: {
      const double dt = io.explicit_options.dt;
      const double t = static_cast<double>(steps_) * dt;
      const bool symplectic = io.integrator == Integrator::symplectic_euler;
      forces(w.current(D), t, acc_ref);
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          const double v_old = w.v[c][i];
          w.v[c][i] = v_old + dt * A(c, i);
          w.p[c][i] += dt * (symplectic ? w.v[c][i] : v_old);
          ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
        }
        return ok;
      }));
      last_dt_ = dt;
      time_ = static_cast<double>(steps_ + 1) * dt;
      break;
    }
    case Integrator::verlet: {
      // Velocity Verlet: half kick, drift, force, half kick. The force of the end
      // of a step is the start of the next (kept in ax, ay, az). Damping makes the
      // force depend on the velocity: it is evaluated at the predicted end velocity
      // v + dt a (the half-kicked one would cost an order of accuracy). Without
      // damping or drag this is exactly velocity Verlet.
      const double dt = io.explicit_options.dt;
      const double t = static_cast<double>(steps_) * dt;
      if (!w.verlet_primed) {
        detail::VectorRef a_ref;
        for (std::size_t c = 0; c < dims; ++c) a_ref.x[c] = w.a[c];
        forces(w.current(D), t, a_ref);
        w.verlet_primed = true;
      }
      const std::size_t size = dims * n;
      w.tmp_v.resize(size);
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          const double v_half = w.v[c][i] + 0.5 * dt * w.a[c][i];
          w.tmp_v[c * n + i] = v_half + 0.5 * dt * w.a[c][i];  // predicted end velocity
          w.v[c][i] = v_half;
          w.p[c][i] += dt * v_half;
          ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(v_half);
        }
        return ok;
      }));
      const double* pp[3] = {w.p[0], w.p[1], w.p[2]};
      const double* vv[3] = {w.tmp_v.data(), w.tmp_v.data() + n, w.tmp_v.data() + 2 * n};
      forces(w.state(pp, vv, D), t + dt, acc_ref);
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          w.v[c][i] += 0.5 * dt * A(c, i);
          w.a[c][i] = A(c, i);
          ok = ok && std::isfinite(w.v[c][i]);
        }
        return ok;
      }));
      last_dt_ = dt;
      time_ = static_cast<double>(steps_ + 1) * dt;
      break;
    }
    case Integrator::rk4: {
      const double h = io.explicit_options.dt;
      const double t = static_cast<double>(steps_) * h;
      const std::size_t size = dims * n;
      w.tmp_p.resize(size);
      w.tmp_v.resize(size);
      w.sum_p.resize(size);
      w.sum_v.resize(size);
      const double* tp[3] = {w.tmp_p.data(), w.tmp_p.data() + n, w.tmp_p.data() + 2 * n};
      const double* tv[3] = {w.tmp_v.data(), w.tmp_v.data() + n, w.tmp_v.data() + 2 * n};
      const detail::StateRef stage = w.state(tp, tv, D);
      // k1 at the state itself; stages 2..4 at y + h c k.
      forces(w.current(D), t, acc_ref);
      const double weights[4] = {1.0, 2.0, 2.0, 1.0};
      const double nodes[4] = {0.0, 0.5, 0.5, 1.0};
      for (int s = 0; s < 4; ++s) {
        // Accumulate k_s = (v_s, a_s) and form the next stage state from it.
        const double* vs[3] = {s == 0 ? w.v[0] : tv[0], s == 0 ? w.v[1] : tv[1], s == 0 ? w.v[2] : tv[2]};
        const double next = s < 3 ? nodes[s + 1] : 0.0;
        detail::parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
          for (std::size_t c = 0; c < dims; ++c)
            for (std::size_t i = b; i < e; ++i) {
              const std::size_t k = c * n + i;
              const double kp = vs[c][i], kv = w.acc[k];
              w.sum_p[k] = (s == 0 ? 0.0 : w.sum_p[k]) + weights[s] * kp;
              w.sum_v[k] = (s == 0 ? 0.0 : w.sum_v[k]) + weights[s] * kv;
              if (s < 3) {
                w.tmp_p[k] = w.p[c][i] + next * h * kp;
                w.tmp_v[k] = w.v[c][i] + next * h * kv;
              }
            }
        });
        if (s < 3) forces(stage, t + nodes[s + 1] * h, acc_ref);
      }
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          w.p[c][i] += h / 6.0 * w.sum_p[c * n + i];
          w.v[c][i] += h / 6.0 * w.sum_v[c * n + i];
          ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
        }
        return ok;
      }));
      last_dt_ = h;
      time_ = static_cast<double>(steps_ + 1) * h;
      break;
    }
    case Integrator::implicit_euler: {
      const double dt = io.implicit_euler.dt;
      const double t1 = static_cast<double>(steps_ + 1) * dt;
      const detail::ImplicitSolve solve = detail::implicit_euler_solve(w.net, model, w.current(D), w.mass, t1,
                                                                       io.implicit_euler, threads, w.dv);
      if (solve.bad_vertex >= 0)
        non_finite(steps_, time_, solve.bad_vertex, w.current(D), "the spring force");
      TC_REQUIRE(std::isfinite(solve.residual) && solve.residual <= io.implicit_euler.cg_tolerance * 10,
                 NumericalError,
                 "Mechanics: step " << steps_ << " (t = " << time_
                                    << "): the conjugate-gradient solve of implicit_euler"
                                    << " reached residual " << solve.residual << " after " << solve.iterations
                                    << " iterations (cg_tolerance " << io.implicit_euler.cg_tolerance
                                    << ", cg_max_iterations " << io.implicit_euler.cg_max_iterations << ")");
      solver_iterations_ += solve.iterations;
      finish(vertex_pass(n, threads, [&](std::size_t i) {
        bool ok = true;
        for (std::size_t c = 0; c < dims; ++c) {
          w.v[c][i] += w.dv[c * n + i];
          w.p[c][i] += dt * w.v[c][i];
          ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
        }
        return ok;
      }));
      last_dt_ = dt;
      time_ = t1;
      break;
    }
    case Integrator::dopri5: {
      const AdaptiveOptions& ao = io.adaptive;
      const std::size_t size = dims * n;
      for (auto& k : w.kp) k.resize(size);
      for (auto& k : w.kv) k.resize(size);
      w.tmp_p.resize(size);
      w.tmp_v.resize(size);
      const double* tp[3] = {w.tmp_p.data(), w.tmp_p.data() + n, w.tmp_p.data() + 2 * n};
      const double* tv[3] = {w.tmp_v.data(), w.tmp_v.data() + n, w.tmp_v.data() + 2 * n};
      const detail::StateRef stage = w.state(tp, tv, D);
      if (!w.fsal) {
        forces(w.current(D), time_, Workspace::soa(w.kv[0], n, D));
        for (std::size_t c = 0; c < dims; ++c) std::copy(w.v[c], w.v[c] + n, w.kp[0].data() + c * n);
        w.fsal = true;
      }
      double h = ao.fixed_step ? ao.dt : std::min(w.next_dt, ao.dt_max);
      // Do not step across the end of the ramp (a kink in the rest lengths) or the
      // time a run asked to stop at.
      const double ramp_end = model.ramp_time;
      if (!ao.fixed_step && ramp_end > time_ && time_ + h > ramp_end) h = ramp_end - time_;
      if (!ao.fixed_step && horizon_ > time_ && time_ + h > horizon_) h = horizon_ - time_;
      for (;;) {
        TC_REQUIRE(ao.fixed_step || h >= ao.dt_min, NumericalError,
                   "Mechanics: step " << steps_ << " (t = " << time_
                                      << "): dopri5 needs a step below dt_min = " << ao.dt_min
                                      << " to meet rtol = " << ao.rtol << ", atol = " << ao.atol);
        for (int s = 1; s < 7; ++s) {
          detail::parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t c = 0; c < dims; ++c)
              for (std::size_t i = b; i < e; ++i) {
                const std::size_t k = c * n + i;
                double sp = 0, sv = 0;
                for (int j = 0; j < s; ++j) {
                  sp += dp_a[s][j] * w.kp[static_cast<std::size_t>(j)][k];
                  sv += dp_a[s][j] * w.kv[static_cast<std::size_t>(j)][k];
                }
                w.tmp_p[k] = w.p[c][i] + h * sp;
                w.tmp_v[k] = w.v[c][i] + h * sv;
                w.kp[static_cast<std::size_t>(s)][k] = w.tmp_v[k];
              }
          });
          forces(stage, time_ + dp_c[s] * h, Workspace::soa(w.kv[static_cast<std::size_t>(s)], n, D));
        }
        // The 7th stage state is the 5th-order solution; the error is h sum e_j k_j.
        const double err2 = detail::parallel_sum(n, threads, 0.0, [&](std::size_t b, std::size_t e) {
          double sum = 0;
          for (std::size_t c = 0; c < dims; ++c)
            for (std::size_t i = b; i < e; ++i) {
              const std::size_t k = c * n + i;
              double ep = 0, ev = 0;
              for (int j = 0; j < 7; ++j) {
                ep += dp_e[j] * w.kp[static_cast<std::size_t>(j)][k];
                ev += dp_e[j] * w.kv[static_cast<std::size_t>(j)][k];
              }
              const double sp = ao.atol + ao.rtol * std::max(std::abs(w.p[c][i]), std::abs(w.tmp_p[k]));
              const double sv = ao.atol + ao.rtol * std::max(std::abs(w.v[c][i]), std::abs(w.tmp_v[k]));
              sum += (h * ep / sp) * (h * ep / sp) + (h * ev / sv) * (h * ev / sv);
            }
          return sum;
        });
        const double err = std::sqrt(err2 / static_cast<double>(std::max<std::size_t>(2 * size, 1)));
        const double grow = err > 0 ? ao.safety * std::pow(err, -0.2) : 5.0;
        if (ao.fixed_step || (std::isfinite(err) && err <= 1.0)) {
          finish(vertex_pass(n, threads, [&](std::size_t i) {
            bool ok = true;
            for (std::size_t c = 0; c < dims; ++c) {
              w.p[c][i] = w.tmp_p[c * n + i];
              w.v[c][i] = w.tmp_v[c * n + i];
              ok = ok && std::isfinite(w.p[c][i]) && std::isfinite(w.v[c][i]);
            }
            return ok;
          }));
          std::swap(w.kp[0], w.kp[6]);  // first same as last
          std::swap(w.kv[0], w.kv[6]);
          last_dt_ = h;
          time_ += h;
          w.next_dt = std::clamp(h * std::clamp(grow, 0.2, 5.0), ao.dt_min, ao.dt_max);
          break;
        }
        ++rejected_;
        h *= std::clamp(std::isfinite(grow) ? grow : 0.2, 0.2, 1.0);
      }
      break;
    }
  }
  ++steps_;
}

std::int64_t Mechanics::run(const Run& r) {
  TC_REQUIRE(r.every >= 1, ValueError, "Mechanics::run: every = " << r.every << " must be >= 1");
  TC_REQUIRE(r.max_steps >= 0, ValueError, "Mechanics::run: max_steps = " << r.max_steps << " must be >= 0");
  horizon_ = r.until_time;
  // A callback may throw (Ctrl-C from Python): the horizon must not outlive the run.
  struct ResetHorizon {
    double& horizon;
    ~ResetHorizon() { horizon = std::numeric_limits<double>::infinity(); }
  } reset{horizon_};
  std::int64_t taken = 0;
  while (taken < r.max_steps && time_ < r.until_time) {
    step();
    ++taken;
    const bool stop = r.stop && r.stop(*this);
    if (r.progress && (taken % r.every == 0 || stop)) r.progress(*this);
    if (stop) break;
  }
  if (r.progress && taken % r.every != 0) r.progress(*this);
  return taken;
}

Diagnostics Mechanics::diagnostics() const {
  const_cast<Mechanics*>(this)->refresh();
  const Workspace& w = *work_;
  const std::size_t n = w.n;
  const auto dims = static_cast<std::size_t>(dim_);
  Diagnostics d;
  d.step = steps_;
  d.time = time_;
  d.kinetic = detail::parallel_sum(n, w.threads, 0.0, [&](std::size_t b, std::size_t e) {
    double s = 0;
    for (std::size_t i = b; i < e; ++i) {
      double v2 = 0;
      for (std::size_t c = 0; c < dims; ++c) v2 += w.v[c][i] * w.v[c][i];
      s += 0.5 * w.mass.of(i) * v2;
    }
    return s;
  });
  d.potential = detail::potential_energy(w.net, options_.springs, w.current(dim_), time_, w.threads);
  for (std::size_t c = 0; c < dims; ++c)
    d.momentum[c] = detail::parallel_sum(n, w.threads, 0.0, [&](std::size_t b, std::size_t e) {
      double s = 0;
      for (std::size_t i = b; i < e; ++i) s += w.mass.of(i) * w.v[c][i];
      return s;
    });
  if (dim_ >= 2) {
    auto component = [&](std::size_t x, std::size_t y) {
      return detail::parallel_sum(n, w.threads, 0.0, [&](std::size_t b, std::size_t e) {
        double s = 0;
        for (std::size_t i = b; i < e; ++i)
          s += w.mass.of(i) * (w.p[x][i] * w.v[y][i] - w.p[y][i] * w.v[x][i]);
        return s;
      });
    };
    d.angular_momentum[2] = component(0, 1);
    if (dim_ == 3) {
      d.angular_momentum[0] = component(1, 2);
      d.angular_momentum[1] = component(2, 0);
    }
  }
  return d;
}

}  // namespace topocoll
