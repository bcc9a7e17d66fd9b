#include "topocoll/scene/fold_scene.hpp"

#include <cmath>

#include "core/check.hpp"
#include "scene/scene_checks.hpp"
#include "topocoll/complex/builders.hpp"

namespace topocoll {

void FoldOptions::validate() const {
  TC_REQUIRE(dimension == 2 || dimension == 3, ValueError,
             "fold: dimension " << dimension << " is not 2 or 3");
  TC_REQUIRE(nx >= 3, ValueError, "fold: nx = " << nx << " must be at least 3");
  TC_REQUIRE(dimension == 2 || ny >= 1, ValueError, "fold: ny = " << ny << " must be at least 1");
  auto positive = [](double x, const char* what) { detail::require_positive("fold", what, x); };
  auto non_negative = [](double x, const char* what) { detail::require_non_negative("fold", what, x); };
  positive(a, "a");
  non_negative(k, "k");
  non_negative(mu, "mu");
  positive(m, "m");
  non_negative(ramp_time, "T_ramp");
  positive(epsilon, "epsilon");
  non_negative(drag, "drag");
  integrator.validate();
  TC_REQUIRE(threads >= 0, ValueError, "fold: threads = " << threads << " must be >= 0");
}

std::array<double, 3> FoldScene::target(CellId i, CellId j, int k) const {
  const auto w = wedge_position(i, j, k, options_.nx, options_.a);
  return options_.dimension == 3 ? w : std::array<double, 3>{w[0], w[2], 0.0};
}

FoldScene::FoldScene(const FoldOptions& options) : options_(options) {
  options_.validate();
  const CellId nx = options_.nx, ny = options_.dimension == 3 ? options_.ny : 1;
  complex_ = std::make_unique<Complex>(options_.dimension == 3 ? sheet(nx, ny, options_.a)
                                                               : grid(nx, 1, options_.a));
  // Vertex ids of the builders: 3D (i (ny+1) + j) 2 + k, 2D i 2 + k.
  auto id = [&](CellId i, CellId j, int k) {
    return static_cast<Index>(options_.dimension == 3 ? (i * (ny + 1) + j) * 2 + k : i * 2 + k);
  };
  const auto n0 = static_cast<std::size_t>(complex_->count(0));
  std::vector<std::array<double, 3>> goal(n0);
  for (CellId i = 0; i <= nx; ++i)
    for (CellId j = 0; j <= (options_.dimension == 3 ? ny : 0); ++j)
      for (int k = 0; k < 2; ++k) goal[static_cast<std::size_t>(id(i, j, k))] = target(i, j, k);
  auto view = complex_->view();
  auto L0_target = complex_->fields(1).add("L0_target", FieldType::float64(), true).values<double>();
  for (std::size_t e = 0; e < static_cast<std::size_t>(view->count(1)); ++e) {
    const auto& p = goal[static_cast<std::size_t>(view->faces(1).row(e)[0])];
    const auto& q = goal[static_cast<std::size_t>(view->faces(1).row(e)[1])];
    L0_target[e] = std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
  }
  for (CellId j = 0; j <= (options_.dimension == 3 ? ny : 0); ++j)
    for (int k = 0; k < 2; ++k) end_pairs_.emplace_back(id(0, j, k), id(nx, j, k));

  MechanicsOptions mo;
  mo.springs.sides = {options_.k, options_.mu};
  mo.springs.diagonals = {options_.k, options_.mu};
  mo.springs.rest_start = options_.a;  // the flat sheet: every side has length a
  mo.springs.rest_end_field = "L0_target";
  mo.springs.ramp_time = options_.ramp_time;
  mo.springs.mass = options_.m;
  mo.springs.drag = options_.drag;
  if (options_.ramp_time == 0) {  // no ramp: rest at the target from the start
    mo.springs.rest_start_field = "L0_target";
  }
  mo.integrator = options_.integrator;
  mo.threads = options_.threads;
  mo.precision = options_.precision;
  mechanics_ = std::make_unique<Mechanics>(*complex_, mo);
}

FoldScene::~FoldScene() = default;

double FoldScene::gap() const {
  return detail::pair_distance_range(*complex_, end_pairs_).second;
}

std::int64_t FoldScene::run_until_closed(std::int64_t max_steps,
                                         const std::function<void(const Mechanics&)>& progress,
                                         std::int64_t every) {
  Mechanics::Run run;
  run.max_steps = max_steps;
  run.stop = [this](const Mechanics&) { return closed(); };
  run.progress = progress;
  run.every = every;
  mechanics_->run(run);
  return closed() ? mechanics_->steps() : -1;
}

}  // namespace topocoll
