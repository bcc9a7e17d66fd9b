#include "topocoll/dynamics/mechanics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/check.hpp"
#include "core/parallel.hpp"
#include "dynamics/integrators/step.hpp"
#include "dynamics/stability.hpp"

namespace topocoll {

using detail::acceleration_names;
using detail::position_names;
using detail::velocity_names;

namespace {
bool carries_acceleration(Integrator i) {
  return i == Integrator::paper_euler || i == Integrator::verlet;
}
bool explicit_scheme(Integrator i) {
  return i != Integrator::implicit_euler && i != Integrator::dopri5;
}

/// Stores a float32 state back into the fields when a call ends, also by an exception.
struct StoreOnExit {
  std::function<void()> store;
  ~StoreOnExit() { store(); }
};
}  // namespace

std::string_view name(Precision precision) {
  return precision == Precision::float32 ? "float32" : "float64";
}

Precision parse_precision(std::string_view name) {
  if (name == "float64") return Precision::float64;
  if (name == "float32") return Precision::float32;
  TC_FAIL(ValueError, "unknown precision '" << name << "' (float64 or float32)");
}

void MechanicsOptions::validate() const {
  springs.validate();
  integrator.validate();
  TC_REQUIRE(threads >= 0, ValueError,
             "mechanics options: threads = " << threads << " must be >= 0 (0: every core)");
  TC_REQUIRE(precision == Precision::float64 || explicit_scheme(integrator.integrator), ValueError,
             "mechanics options: precision float32 is for the explicit integrators (paper_euler, euler, "
             "symplectic_euler, verlet, rk4), not "
                 << name(integrator.integrator));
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

void Mechanics::load_single() {
  detail::MechanicsWorkspace& w = *work_;
  detail::SingleState& s = w.single;
  const std::size_t n = w.n, dims = static_cast<std::size_t>(dim_);
  const bool with_a = carries_acceleration(options_.integrator.integrator);
  s.n = n;
  s.storage.resize((with_a ? 3 : 2) * dims * n);
  s.acc.resize(dims * n);
  for (std::size_t c = 0; c < dims; ++c) {
    s.p[c] = s.storage.data() + c * n;
    s.v[c] = s.storage.data() + (dims + c) * n;
    s.a[c] = with_a ? s.storage.data() + (2 * dims + c) * n : nullptr;
  }
  detail::parallel_blocks(n, w.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = 0; c < dims; ++c)
      for (std::size_t i = b; i < e; ++i) {
        s.p[c][i] = static_cast<float>(w.p[c][i]);
        s.v[c][i] = static_cast<float>(w.v[c][i]);
        if (with_a) s.a[c][i] = static_cast<float>(w.a[c][i]);
      }
  });
  s.loaded = true;
  s.dirty = false;
  s.topology_version = complex_.topology_version();
}

void Mechanics::store_single() {
  detail::MechanicsWorkspace& w = *work_;
  detail::SingleState& s = w.single;
  // Only a step since the last copy makes it newer than the fields (and a step
  // follows any topology change first, so the columns are the current ones).
  if (!s.dirty) return;
  s.dirty = false;
  const std::size_t dims = static_cast<std::size_t>(dim_);
  const bool with_a = carries_acceleration(options_.integrator.integrator);
  detail::parallel_blocks(w.n, w.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = 0; c < dims; ++c)
      for (std::size_t i = b; i < e; ++i) {
        w.p[c][i] = s.p[c][i];
        w.v[c][i] = s.v[c][i];
        if (with_a) w.a[c][i] = s.a[c][i];
      }
  });
}

void Mechanics::step() {
  // The fields are the state between calls: a float32 state is taken from them afresh.
  work_->single.loaded = false;
  const StoreOnExit store{[this] { store_single(); }};
  advance();
}

void Mechanics::advance() {
  refresh();
  detail::MechanicsWorkspace& w = *work_;
  const bool single = options_.precision == Precision::float32;
  // A callback that changed the topology has stored the state first: take it again.
  if (single && (!w.single.loaded || w.single.topology_version != complex_.topology_version())) load_single();
  // From here a failed step leaves a partly updated state, stored as in float64 runs.
  if (single) w.single.dirty = true;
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
  const auto explicit_step = [&](auto integrate) {
    if (single)
      integrate(step, static_cast<detail::StateColumns<float>&>(w.single));
    else
      integrate(step, static_cast<detail::StateColumns<double>&>(w));
  };
  switch (options_.integrator.integrator) {
    case Integrator::paper_euler:
      explicit_step([](auto& s, auto& state) { detail::paper_euler_step(s, state); });
      break;
    case Integrator::euler:
      explicit_step([](auto& s, auto& state) { detail::euler_step(s, state); });
      break;
    case Integrator::symplectic_euler:
      explicit_step([](auto& s, auto& state) { detail::symplectic_euler_step(s, state); });
      break;
    case Integrator::verlet:
      explicit_step([](auto& s, auto& state) { detail::verlet_step(s, state); });
      break;
    case Integrator::rk4:
      explicit_step([](auto& s, auto& state) { detail::rk4_step(s, state); });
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
  work_->single.loaded = false;
  const bool single = options_.precision == Precision::float32;
  const StoreOnExit store{[this] { store_single(); }};
  std::int64_t taken = 0;
  while (taken < r.max_steps && time_ < r.until_time) {
    advance();
    ++taken;
    // Callbacks read the fields: a float32 state is copied there first.
    const bool report = r.progress && taken % r.every == 0;
    if (single && (r.stop || report)) store_single();
    const bool stop = r.stop && r.stop(*this);
    if (r.progress && (report || stop)) r.progress(*this);
    if (stop) break;
  }
  if (r.progress && taken % r.every != 0) {
    store_single();
    r.progress(*this);
  }
  return taken;
}

StiffestMode Mechanics::stiffest_mode() const {
  const_cast<Mechanics*>(this)->refresh();
  return detail::stiffest_mode(work_->net, options_.springs, work_->mass);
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
