// The growing tissue: a row of Odell squares that grow and divide under the mechanics.
#include "topocoll/scene/growth_scene.hpp"

#include <chrono>
#include <cmath>

#include "core/check.hpp"
#include "rewrite/apply/random.hpp"
#include "scene/scene_checks.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/io/time_series.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"

namespace topocoll {

namespace {

// The purpose tag of the rate stream (random.hpp draws from (seed, step, purpose)).
constexpr std::uint64_t rate_stream = 0x67726f77;  // "grow"

}  // namespace

void GrowthOptions::validate() const {
  TC_REQUIRE(initial_cells >= 1, ValueError, "growth: initial_cells = " << initial_cells << " must be >= 1");
  auto positive = [](double x, const char* what) { detail::require_positive("growth", what, x); };
  auto non_negative = [](double x, const char* what) { detail::require_non_negative("growth", what, x); };
  positive(a, "a");
  non_negative(k, "k");
  non_negative(mu, "mu");
  positive(cell_mass, "cell_mass");
  non_negative(growth_rate, "growth_rate");
  TC_REQUIRE(std::isfinite(rate_spread) && rate_spread >= 0 && rate_spread < 1, ValueError,
             "growth: rate_spread = " << rate_spread << " must be in [0, 1)");
  TC_REQUIRE(std::isfinite(division_area) && division_area > 1, ValueError,
             "growth: division_area = " << division_area << " must be > 1 (a cell is born with area 1)");
  TC_REQUIRE(grow_every >= 1, ValueError, "growth: grow_every = " << grow_every << " must be >= 1");
  TC_REQUIRE(divide_every >= 1, ValueError, "growth: divide_every = " << divide_every << " must be >= 1");
  non_negative(drag, "drag");
  integrator.validate();
  TC_REQUIRE(threads >= 0, ValueError, "growth: threads = " << threads << " must be >= 0");
}

namespace {

/// The row's fields beyond positions: rest lengths and the growth axis on the edges,
/// mass and rate on the cells, the vertex masses; and how they split.
void add_tissue_fields(Complex& c, double a, double cell_mass) {
  // The growing edges are the apical and basal sides: horizontal in the flat row.
  auto view = c.view();
  const auto py = c.field(0, "py").values<const double>();
  auto L0 = c.fields(1).add("L0", FieldType::float64(), true).values<double>();
  auto grows = c.fields(1).add("grows", FieldType::boolean(), true).values<std::uint8_t>();
  for (std::size_t e = 0; e < static_cast<std::size_t>(c.count(1)); ++e) {
    const auto ends = view->faces(1).row(e);
    L0[e] = a;
    grows[e] = py[static_cast<std::size_t>(ends[0])] == py[static_cast<std::size_t>(ends[1])] ? 1 : 0;
  }
  auto mass = c.fields(2).add("mass", FieldType::float64(), true).values<double>();
  for (double& x : mass) x = cell_mass;
  c.fields(2).add("rate", FieldType::float64(), true);
  c.fields(0).add("m", FieldType::float64(), true);
  // Extensive quantities halve when their cell splits; the growth axis and rate are inherited.
  c.values().set_policy(1, "L0", {MergeRule::average, SplitRule::divide});
  c.values().set_policy(1, "grows", {MergeRule::keep, SplitRule::copy});
  c.values().set_policy(2, "mass", {MergeRule::sum, SplitRule::divide});
  c.values().set_policy(2, "rate", {MergeRule::average, SplitRule::copy});
}

MechanicsOptions tissue_mechanics(const GrowthOptions& o) {
  MechanicsOptions mo;
  mo.springs.sides = {o.k, o.mu};
  mo.springs.diagonals = {o.k, o.mu};
  mo.springs.rest_start_field = "L0";
  mo.springs.varying_rest_lengths = true;
  mo.springs.mass_field = "m";
  mo.springs.drag = o.drag;
  mo.integrator = o.integrator;
  mo.threads = o.threads;
  return mo;
}

rewrite::Patch tissue_division(const GrowthOptions& o, const Complex& c) {
  // The new vertices take the mean of their edge's ends: position, velocity and the
  // accelerations the mechanics added for integrators that carry them.
  std::vector<std::string> means{"px", "py", "vx", "vy"};
  for (const char* f : {"ax", "ay"})
    if (c.fields(0).contains(f)) means.emplace_back(f);
  return models::quad_division(o.division_area * o.a * o.a, "grows", "L0", means);
}

}  // namespace

GrowthScene::GrowthScene(const GrowthOptions& options) : options_(options) {
  options_.validate();
  complex_ = std::make_unique<Complex>(grid(options_.initial_cells, 1, options_.a));
  add_tissue_fields(*complex_, options_.a, options_.cell_mass);
  draw_rates(0);
  share_masses();
  mechanics_ = std::make_unique<Mechanics>(*complex_, tissue_mechanics(options_));
  division_ = std::make_unique<rewrite::CompiledPatch>(tissue_division(options_, *complex_), *complex_);
}

GrowthScene::~GrowthScene() = default;

double GrowthScene::mass() const {
  double total = 0;
  for (double x : complex_->field(2, "mass").values<const double>()) total += x;
  return total;
}

void GrowthScene::draw_rates(CellId first) {
  auto rate = complex_->field(2, "rate").values<double>();
  for (CellId f = first; f < complex_->count(2); ++f) {
    const double u = detail::uniform(detail::draw(options_.seed, f, rate_stream));
    rate[static_cast<std::size_t>(f)] = options_.growth_rate * (1 + options_.rate_spread * (2 * u - 1));
  }
}

void GrowthScene::share_masses() {
  Complex& c = *complex_;
  auto view = c.view();
  const auto cell_mass = c.field(2, "mass").values<const double>();
  auto m = c.field(0, "m").values<double>();
  std::fill(m.begin(), m.end(), 0.0);
  const Csr& loops = view->loops();
  // Summed cell by cell, in id order: the same result for any thread count.
  for (std::size_t f = 0; f < loops.rows(); ++f) {
    const auto corners = loops.row(f);
    const double share = cell_mass[f] / static_cast<double>(corners.size());
    for (Index v : corners) m[static_cast<std::size_t>(v)] += share;
  }
  c.field(0, "m").set_all_present();  // the new vertices had none
}

void GrowthScene::grow() {
  Complex& c = *complex_;
  const double elapsed = mechanics_->time() - grown_until_;
  grown_until_ = mechanics_->time();
  auto view = c.view();
  const Csr& cells_of_edge = view->cofaces(1);
  const auto rate = c.field(2, "rate").values<const double>();
  const auto grows = c.field(1, "grows").values<const std::uint8_t>();
  auto L0 = c.field(1, "L0").values<double>();
  for (std::size_t e = 0; e < L0.size(); ++e) {
    if (!grows[e]) continue;
    // An apical or basal side belongs to one cell: it grows at that cell's rate.
    const Index cell = cells_of_edge.row(e)[0];
    L0[e] *= std::exp(rate[static_cast<std::size_t>(cell)] * elapsed);
  }
  // A cell gains mass as it grows (its density stays), so that daughters are born
  // as heavy as their mother was: the time step stays stable over generations.
  auto mass = c.field(2, "mass").values<double>();
  for (std::size_t f = 0; f < mass.size(); ++f) mass[f] *= std::exp(rate[f] * elapsed);
  share_masses();
  mechanics_->reload_rest_lengths();
}

std::int64_t GrowthScene::divide() {
  Complex& c = *complex_;
  ++stats_.division_tries;
  const CellId before = c.count(2);
  const double mass_before = mass();
  ApplyOptions o;
  o.seed = options_.seed;
  o.first_step = stats_.division_tries;
  o.threads = options_.threads;
  const ApplyResult r = apply(c, *division_, o);
  const std::int64_t divided = r.applied.empty() ? 0 : r.applied[0];
  if (divided == 0) return 0;
  TC_REQUIRE(c.count(2) == before + divided, std::logic_error,
             "internal error: " << divided << " divisions made " << c.count(2) - before << " cells");
  ++stats_.division_batches;
  stats_.mass_before_division = mass_before;
  stats_.divisions += divided;
  // Divisions free no id: the daughters are the new ids, each drawing its own rate.
  draw_rates(before);
  share_masses();
  return divided;
}

std::int64_t GrowthScene::step() {
  auto t0 = std::chrono::steady_clock::now();
  mechanics_->step();
  stats_.seconds_mechanics += detail::seconds_since(t0);
  const std::int64_t n = mechanics_->steps();
  std::int64_t divided = 0;
  if (n % options_.grow_every == 0) {
    t0 = std::chrono::steady_clock::now();
    grow();
    stats_.seconds_growth += detail::seconds_since(t0);
  }
  if (n % options_.divide_every == 0) {
    t0 = std::chrono::steady_clock::now();
    divided = divide();
    stats_.seconds_division += detail::seconds_since(t0);
  }
  return divided;
}

std::int64_t GrowthScene::run(const Run& run) {
  TC_REQUIRE(run.until_cells > 0 || run.max_steps > 0, ValueError,
             "GrowthScene::run: give until_cells or max_steps (or both)");
  TC_REQUIRE(run.until_cells >= 0 && run.max_steps >= 0, ValueError,
             "GrowthScene::run: until_cells and max_steps must be >= 0");
  TC_REQUIRE(run.every >= 1 && run.frame_every >= 1, ValueError,
             "GrowthScene::run: every and frame_every must be >= 1");
  std::unique_ptr<TimeSeriesWriter> series;
  if (!run.series.empty()) {
    if (run.series.has_parent_path()) std::filesystem::create_directories(run.series.parent_path());
    series = std::make_unique<TimeSeriesWriter>(run.series);
    series->write(*complex_, mechanics_->time());
  }
  auto done = [&](std::int64_t taken) {
    return (run.until_cells > 0 && cells() >= run.until_cells) ||
           (run.max_steps > 0 && taken >= run.max_steps);
  };
  std::int64_t taken = 0;
  while (!done(taken)) {
    const std::int64_t divided = step();
    ++taken;
    if (series && taken % run.frame_every == 0) series->write(*complex_, mechanics_->time());
    if (run.progress && (divided > 0 || taken % run.every == 0)) run.progress(*this);
  }
  if (series) {
    if (taken % run.frame_every != 0) series->write(*complex_, mechanics_->time());
    series->close();
  }
  if (run.progress) run.progress(*this);
  return taken;
}

}  // namespace topocoll
