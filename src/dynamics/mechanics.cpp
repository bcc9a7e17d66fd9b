#include "topocoll/dynamics/mechanics.hpp"

#include <algorithm>
#include <cmath>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "dynamics/integrators/step.hpp"

namespace topocoll {

using detail::acceleration_names;
using detail::position_names;
using detail::velocity_names;

namespace {
bool carries_acceleration(Integrator i) {
  return i == Integrator::paper_euler || i == Integrator::verlet;
}
}  // namespace

void MechanicsOptions::validate() const {
  springs.validate();
  integrator.validate();
  TC_REQUIRE(threads >= 0, ValueError,
             "mechanics options: threads = " << threads << " must be >= 0 (0: every core)");
}

Mechanics::Mechanics(Complex& complex, MechanicsOptions options)
    : complex_(complex), options_(std::move(options)), work_(std::make_unique<detail::MechanicsWorkspace>()) {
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

const SpringUpdate& Mechanics::last_spring_update() const {
  return work_->last_update;
}

double Mechanics::ramp(double t) const {
  return detail::ramp_fraction(options_.springs, t);
}

void Mechanics::reload_rest_lengths() {
  TC_REQUIRE(options_.springs.varying_rest_lengths, ValueError,
             "Mechanics::reload_rest_lengths: set springs.varying_rest_lengths when the rest lengths change");
  // The springs an update keeps would keep their old rest lengths: follow the
  // topology first, then re-read them all.
  follow_topology();
  topocoll::reload_rest_lengths(complex_, options_.springs, work_->net);
}

void Mechanics::follow_topology() {
  detail::MechanicsWorkspace& w = *work_;
  if (w.compiled && w.net.topology_version == complex_.topology_version()) return;
  if (!w.compiled) {
    w.net = compile_springs(complex_, options_.springs);
    w.compiled = true;
  } else {
    w.last_update = update_springs(complex_, options_.springs, w.net);
  }
  w.verlet_primed = false;
  w.fsal = false;
}

void Mechanics::refresh() {
  detail::MechanicsWorkspace& w = *work_;
  follow_topology();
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

void Mechanics::step() {
  refresh();
  detail::StepContext step{.w = *work_,
                           .model = options_.springs,
                           .options = options_.integrator,
                           .dim = dim_,
                           .steps = steps_,
                           .time = time_,
                           .last_dt = last_dt_,
                           .rejected = rejected_,
                           .solver_iterations = solver_iterations_,
                           .horizon = horizon_};
  switch (options_.integrator.integrator) {
    case Integrator::paper_euler:
      detail::paper_euler_step(step);
      break;
    case Integrator::euler:
      detail::euler_step(step);
      break;
    case Integrator::symplectic_euler:
      detail::symplectic_euler_step(step);
      break;
    case Integrator::verlet:
      detail::verlet_step(step);
      break;
    case Integrator::rk4:
      detail::rk4_step(step);
      break;
    case Integrator::implicit_euler:
      detail::implicit_euler_step(step);
      break;
    case Integrator::dopri5:
      detail::dopri5_step(step);
      break;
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
  const detail::MechanicsWorkspace& w = *work_;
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
