// The flagship scene: fold, surgery, mechanics on the tube, the token round it.
#include "topocoll/scene/tube_scene.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>

#include "core/check.hpp"
#include "scene/scene_checks.hpp"
#include "topocoll/dynamics/springs.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll {

void TubeOptions::validate() const {
  fold.validate();
  TC_REQUIRE(max_fold_steps >= 0, ValueError, "tube: max_fold_steps = " << max_fold_steps << " must be >= 0");
  TC_REQUIRE(check_every >= 1, ValueError, "tube: check_every = " << check_every << " must be >= 1");
  TC_REQUIRE(settle_steps >= 0, ValueError, "tube: settle_steps = " << settle_steps << " must be >= 0");
  TC_REQUIRE(laps >= 0, ValueError, "tube: laps = " << laps << " must be >= 0");
  TC_REQUIRE(mechanics_per_token_step >= 0, ValueError,
             "tube: mechanics_per_token_step = " << mechanics_per_token_step << " must be >= 0");
}

TubeScene::TubeScene(const TubeOptions& options) : options_(options) {
  options_.validate();
  fold_ = std::make_unique<FoldScene>(options_.fold);
  open_pairs_ = fold_->end_pairs();
  tag_end_cells();
}

void TubeScene::tag_end_cells() {
  Complex& c = complex();
  const int d = options_.fold.dimension - 1;
  const auto n0 = static_cast<std::size_t>(c.count(0));
  // 1: at x = 0, 2: at x = nx a.
  std::vector<std::uint8_t> end_of(n0, 0);
  for (const auto& [u, v] : fold_->end_pairs()) {
    end_of[static_cast<std::size_t>(u)] = 1;
    end_of[static_cast<std::size_t>(v)] = 2;
  }
  SymbolTable& symbols = c.values().symbols();
  const Symbol start = symbols.intern("start"), finish = symbols.intern("finish");
  Column& end = c.fields(d).add("end", FieldType::symbol(), false);
  for (CellId x = 0; x < c.count(d); ++x) {
    const auto vertices = c.incident(d, x, 0);
    const std::uint8_t first = end_of[static_cast<std::size_t>(vertices[0])];
    const bool all_same = std::all_of(vertices.begin(), vertices.end(),
                                      [&](Index v) { return end_of[static_cast<std::size_t>(v)] == first; });
    if (first == 0 || !all_same) continue;
    end.write_symbol(static_cast<std::size_t>(x), first == 1 ? start.id : finish.id);
  }
}

std::pair<double, double> TubeScene::open_pair_distances() const {
  return detail::pair_distance_range(complex(), open_pairs_);
}

double TubeScene::gap() const {
  return open_pairs_.empty() ? 0.0 : open_pair_distances().second / options_.fold.a;
}

std::string_view name(TubeScene::Phase phase) {
  switch (phase) {
    case TubeScene::Phase::folding:
      return "folding";
    case TubeScene::Phase::closed:
      return "closed";
    case TubeScene::Phase::settling:
      return "settling";
    case TubeScene::Phase::token:
      return "token";
  }
  return "?";
}

namespace {

/// The pairs of end cells the surgery merges to close the sheet: ny faces in 3D, one edge in 2D.
std::int64_t end_cell_pairs(const FoldOptions& o) {
  return o.dimension == 3 ? o.ny : 1;
}

/// The cells of the sheet's tube: closed_ring_of_cubes(nx, ny) in 3D, ring(nx) in 2D.
Counts tube_counts(const FoldOptions& o) {
  const CellId n = o.nx, m = o.ny;
  if (o.dimension == 2) return {2 * n, 3 * n, n, 0};
  return {2 * n * (m + 1), 2 * n * (m + 1) + 2 * n * m + n * (m + 1), 2 * n * m + n * (m + 1) + n * m, n * m};
}

}  // namespace

void TubeScene::check_tube(TubeSummary& s, const TubeOptions& o) {
  const std::int64_t expected = end_cell_pairs(o.fold);
  const std::vector<CellId> tube_betti =
      o.fold.dimension == 3 ? std::vector<CellId>{1, 1, 0, 0} : std::vector<CellId>{1, 1, 0};
  std::ostringstream why;
  if (s.merged_pairs < expected)
    why << "the sheet did not close within " << o.max_fold_steps << " steps (" << s.merged_pairs << " of "
        << expected << " pairs of end cells merged)";
  else if (s.merged_pairs > expected)
    why << "the surgery merged " << s.merged_pairs << " pairs where the ends have " << expected;
  else if (!s.valid_after)
    why << "the map is invalid after the surgery";
  else if (s.betti_after != tube_betti)
    why << "the surgery did not make a tube: its Betti numbers are not (1,1,0"
        << (o.fold.dimension == 3 ? ",0" : "") << ")";
  else if (s.after != tube_counts(o.fold))
    // A sheet glued onto itself elsewhere has a tube's Betti numbers too.
    why << "the surgery did not make a tube: its cell counts are not those of the closed ring of cells";
  s.problem = why.str();
  s.tube = s.problem.empty();
}

TubeScene::~TubeScene() = default;

SeamEnergy TubeScene::energy(const std::vector<Index>& seam) const {
  SeamEnergy e;
  e.total = mechanics().diagnostics();
  const Complex& c = complex();
  const int E = c.embedding_dimension();
  static const char* p_names[3] = {"px", "py", "pz"};
  static const char* v_names[3] = {"vx", "vy", "vz"};
  std::array<std::span<const double>, 3> p{}, v{};
  for (int a = 0; a < E; ++a) {
    p[static_cast<std::size_t>(a)] = c.field(0, p_names[a]).values<const double>();
    v[static_cast<std::size_t>(a)] = c.field(0, v_names[a]).values<const double>();
  }
  const Column* mass = c.fields(0).find(mechanics().options().springs.mass_field);
  std::vector<std::uint8_t> on(static_cast<std::size_t>(c.count(0)), 0);
  for (Index x : seam) {
    TC_REQUIRE(x >= 0 && x < c.count(0), std::logic_error,
               "internal error: seam vertex " << x << " of " << c.count(0));
    on[static_cast<std::size_t>(x)] = 1;
  }
  for (Index x : seam) {
    const auto i = static_cast<std::size_t>(x);
    const double m = mass ? mass->values<const double>()[i] : mechanics().options().springs.mass;
    double v2 = 0;
    for (int a = 0; a < E; ++a) v2 += v[static_cast<std::size_t>(a)][i] * v[static_cast<std::size_t>(a)][i];
    e.seam_kinetic += 0.5 * m * v2;
  }
  const SpringNetwork& net = mechanics().network();
  const double r = mechanics().ramp(mechanics().time());
  const SpringClass* params[2] = {&mechanics().options().springs.sides,
                                  &mechanics().options().springs.diagonals};
  for (std::size_t k = 0; k < 2; ++k)
    net.classes[k].for_each_spring([&](Index owner, Index other, double start, double end, Index) {
      const auto a = static_cast<std::size_t>(owner), b = static_cast<std::size_t>(other);
      if (!on[a] || !on[b]) return;
      double L2 = 0;
      for (int d = 0; d < E; ++d) {
        const double x = p[static_cast<std::size_t>(d)][b] - p[static_cast<std::size_t>(d)][a];
        L2 += x * x;
      }
      const double L0 = start + r * (end - start);
      const double stretch = std::sqrt(L2) - L0;
      e.seam_potential += 0.5 * params[k]->k * stretch * stretch;
    });
  return e;
}

namespace {

/// The id of track cell i (row j = 0) of the folded sheet.
Index track_cell(const FoldOptions& o, CellId i) {
  return static_cast<Index>(o.dimension == 3 ? i * o.ny : i);
}

void sort_unique(std::vector<Index>& ids) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
}

/// The seam: the corners of the matched end cells (clauses f1, f2, a1, b1, a2, ...),
/// sorted; `gap` becomes the largest distance of a corner pair, in units of a.
std::vector<Index> seam_of(const Complex& c, const rewrite::PatchMatches& found, const FoldOptions& o,
                           double& gap) {
  const int D = o.dimension;
  const int corners = D == 3 ? 4 : 2;
  std::vector<Index> seam;
  const auto px = c.field(0, "px").values<const double>(), py = c.field(0, "py").values<const double>();
  const auto pz = D == 3 ? c.field(0, "pz").values<const double>() : std::span<const double>{};
  for (std::size_t m = 0; m < found.size(); ++m) {
    const auto cells = found.match(m);
    for (int i = 0; i < corners; ++i) {
      const auto a = static_cast<std::size_t>(cells[static_cast<std::size_t>(2 + 2 * i)]);
      const auto b = static_cast<std::size_t>(cells[static_cast<std::size_t>(3 + 2 * i)]);
      seam.push_back(static_cast<Index>(a));
      seam.push_back(static_cast<Index>(b));
      const double dz = D == 3 ? pz[a] - pz[b] : 0.0;
      gap = std::max(
          gap,
          std::sqrt((px[a] - px[b]) * (px[a] - px[b]) + (py[a] - py[b]) * (py[a] - py[b]) + dz * dz) / o.a);
    }
  }
  sort_unique(seam);
  return seam;
}

}  // namespace

TubeSummary TubeScene::run(const Frame& frame, std::int64_t every) {
  TC_REQUIRE(!ran_, ValueError, "TubeScene::run: the scene has run already (make a new one)");
  TC_REQUIRE(every >= 1, ValueError, "TubeScene::run: every = " << every << " must be >= 1");
  ran_ = true;
  TubeSummary s;
  Complex& c = complex();
  const FoldOptions& o = options_.fold;
  // Only the two end boundaries may meet: any other boundary faces the fold brings
  // together (a wide sheet's ends pass inside each other, docs/scene.md) stay apart.
  const rewrite::CompiledPatch surgery(
      models::surgery(o.dimension, o.epsilon * o.a, 0, {"end", "start", "finish"}), c);
  const std::int64_t expected = end_cell_pairs(o);
  s.before = c.counts();
  s.betti_before = c.betti();

  auto t0 = std::chrono::steady_clock::now();
  fold_and_merge(surgery, expected, s, frame, every);
  s.after = c.counts();
  s.betti_after = c.betti();
  s.valid_after = c.is_valid();
  s.seconds_fold = detail::seconds_since(t0);
  check_tube(s, options_);
  if (!s.tube) return s;
  s.closure_step = s.merges.back().step;
  s.closure_time = s.merges.back().time;

  t0 = std::chrono::steady_clock::now();
  settle(s, frame, every);
  token_lap_run(s, frame);
  s.seconds_after = detail::seconds_since(t0);
  if (frame) frame(*this, Phase::token);
  return s;
}

// Fold; whenever the surgery has matches (it is tried every check_every steps),
// merge them, until every pair of end cells is merged.
void TubeScene::fold_and_merge(const rewrite::CompiledPatch& surgery, std::int64_t expected, TubeSummary& s,
                               const Frame& frame, std::int64_t every) {
  while (s.merged_pairs < expected && mechanics().steps() < options_.max_fold_steps) {
    const rewrite::PatchMatches found = fold_until_match(surgery, s, frame, every);
    if (found.size() == 0) break;
    MergeEvent ev = merge(surgery, found);
    s.merged_pairs += ev.pairs;
    s.merges.push_back(std::move(ev));
    if (frame) frame(*this, Phase::closed);
  }
}

/// Runs the fold until the surgery, tried every check_every steps, matches (or
/// max_fold_steps is reached: no matches).
rewrite::PatchMatches TubeScene::fold_until_match(const rewrite::CompiledPatch& surgery, TubeSummary& s,
                                                  const Frame& frame, std::int64_t every) {
  Complex& c = complex();
  rewrite::PatchMatches found;
  Mechanics::Run run;
  run.max_steps = options_.max_fold_steps - mechanics().steps();
  run.stop = [&](const Mechanics& m) {
    if (m.steps() % options_.check_every != 0) return false;
    ++s.reach_checks;
    // The faces that close the tube pair each end vertex with its partner (the same j
    // and k at the other end): none matches before one such pair is within epsilon.
    if (open_pair_distances().first >= options_.fold.epsilon * options_.fold.a) return false;
    ++s.surgery_checks;
    found = surgery.match(c, {}, options_.fold.threads);
    return found.size() > 0;
  };
  run.every = every;
  if (frame) run.progress = [&](const Mechanics&) { frame(*this, Phase::folding); };
  mechanics().run(run);
  return found;
}

/// Applies the surgery to its matches, with the energy of the seam before and after.
MergeEvent TubeScene::merge(const rewrite::CompiledPatch& surgery, const rewrite::PatchMatches& found) {
  Complex& c = complex();
  MergeEvent ev;
  ev.step = mechanics().steps();
  ev.time = mechanics().time();
  const std::vector<Index> seam = seam_of(c, found, options_.fold, ev.gap);
  ev.before = energy(seam);
  ApplyOptions patch_options;
  patch_options.threads = options_.fold.threads;
  const ApplyResult r = apply(c, surgery, patch_options);
  ev.pairs = r.applied[0];
  if (r.renamed) {
    std::vector<std::pair<Index, Index>> still_open;
    for (auto [u, v] : open_pairs_) {
      u = (*r.renamed)(0, u);
      v = (*r.renamed)(0, v);
      if (u != v) still_open.emplace_back(u, v);
    }
    open_pairs_ = std::move(still_open);
  }
  std::vector<Index> merged;
  for (Index v : seam) merged.push_back(r.renamed ? (*r.renamed)(0, v) : v);
  sort_unique(merged);
  ev.after = energy(merged);
  ev.elsewhere = (ev.after.total.energy() - ev.before.total.energy()) -
                 ((ev.after.seam_potential + ev.after.seam_kinetic) -
                  (ev.before.seam_potential + ev.before.seam_kinetic));
  return ev;
}

/// The mechanics goes on on the tube, watching the energy rise per step.
void TubeScene::settle(TubeSummary& s, const Frame& frame, std::int64_t every) {
  double last = mechanics().diagnostics().energy();
  Mechanics::Run run;
  run.max_steps = options_.settle_steps;
  run.stop = [&](const Mechanics& m) {
    const double now = m.diagnostics().energy();
    s.max_energy_rise_after = std::max(s.max_energy_rise_after, now - last);
    last = now;
    return false;
  };
  run.every = every;
  if (frame) run.progress = [&](const Mechanics&) { frame(*this, Phase::settling); };
  if (options_.settle_steps > 0) mechanics().run(run);
  s.energy_settled = last;
}

void TubeScene::token_lap_run(TubeSummary& s, const Frame& frame) {
  Complex& c = complex();
  const FoldOptions& o = options_.fold;
  const int D = o.dimension;
  // The track: row j = 0 'cell, the other rows 'wall; 'back then 'token at its start.
  SymbolTable& symbols = c.values().symbols();
  const Symbol cell = symbols.intern("cell"), wall = symbols.intern("wall"), back = symbols.intern("back"),
               token = symbols.intern("token");
  Column& value = c.fields(D).contains("value") ? c.fields(D).get("value")
                                                : c.fields(D).add("value", FieldType::symbol());
  for (CellId x = 0; x < c.count(D); ++x)
    value.write_symbol(static_cast<std::size_t>(x), (D == 3 && x % o.ny != 0) ? wall.id : cell.id);
  value.write_symbol(static_cast<std::size_t>(track_cell(o, 0)), back.id);
  value.write_symbol(static_cast<std::size_t>(track_cell(o, 1)), token.id);
  s.token_start = track_cell(o, 1);
  const rewrite::CompiledTransformation move(models::token(D, D - 1), c);
  ApplyOptions once;
  once.threads = o.threads;
  Index at = s.token_start;
  const std::int64_t moves = options_.laps * o.nx;
  for (std::int64_t k = 0; k < moves; ++k) {
    const ApplyResult r = apply(c, move, once);
    s.token_turns += r.applied.size() > 1 ? r.applied[1] : 0;
    // The token is on a neighbour of its last cell (or there still, turned).
    Index next = -1;
    auto is_token = [&](Index x) {
      return c.field(D, "value").values<const std::int32_t>()[static_cast<std::size_t>(x)] == token.id;
    };
    for (Index x : c.neighbors(D, at, D - 1))
      if (is_token(x)) next = x;
    if (next < 0 && is_token(at)) next = at;
    TC_REQUIRE(next >= 0, std::logic_error, "internal error: the token left the track");
    ++s.token_steps;
    if (at == track_cell(o, o.nx - 1) && next == track_cell(o, 0)) ++s.seam_crossings;
    if (next == s.token_start && at == track_cell(o, 0)) ++s.token_laps;
    at = next;
    if (options_.mechanics_per_token_step > 0) {
      Mechanics::Run run;
      run.max_steps = options_.mechanics_per_token_step;
      mechanics().run(run);
    }
    if (frame) frame(*this, Phase::token);
  }
}

std::string describe(const TubeSummary& s, const TubeOptions& o) {
  std::ostringstream out;
  auto counts = [](const Counts& n, int D) {
    std::ostringstream c;
    c << n[0] << " vertices, " << n[1] << " edges, " << n[2] << " faces";
    if (D == 3) c << ", " << n[3] << " volumes";
    return c.str();
  };
  auto betti = [](const std::vector<CellId>& b) {
    std::ostringstream c;
    c << "(";
    for (std::size_t i = 0; i < b.size(); ++i) c << (i ? "," : "") << b[i];
    c << ")";
    return c.str();
  };
  const int D = o.fold.dimension;
  const char* cells = D == 3 ? "faces" : "edges";
  for (const MergeEvent& e : s.merges) {
    out << "surgery: merged " << e.pairs << " pair" << (e.pairs == 1 ? "" : "s") << " of end " << cells
        << " after step " << e.step << " (t = " << e.time << "), largest vertex-pair distance " << e.gap
        << " a < epsilon " << o.fold.epsilon << " a\n";
    const double dE = e.after.total.energy() - e.before.total.energy();
    out << "  energy " << e.before.total.energy() << " -> " << e.after.total.energy() << " (change " << dE
        << "): the seam's springs " << e.before.seam_potential << " -> " << e.after.seam_potential
        << ", its kinetic energy " << e.before.seam_kinetic << " -> " << e.after.seam_kinetic
        << ", elsewhere " << e.elsewhere << "\n";
  }
  if (!s.tube) {
    out << "NOT A TUBE: " << s.problem << "; " << s.surgery_checks << " surgery tries\n";
    out << "before: " << counts(s.before, D) << ", Betti " << betti(s.betti_before) << "\n";
    out << "now:    " << counts(s.after, D) << ", Betti " << betti(s.betti_after) << ", "
        << (s.valid_after ? "valid" : "INVALID") << "\n";
    return out.str();
  }
  out << "closure: the tube closed after step " << s.closure_step << " (t = " << s.closure_time << ")\n";
  out << "before: " << counts(s.before, D) << ", Betti " << betti(s.betti_before) << "\n";
  out << "after:  " << counts(s.after, D) << ", Betti " << betti(s.betti_after) << ", "
      << (s.valid_after ? "valid" : "INVALID") << "\n";
  out << "after the closure: largest energy rise per step " << s.max_energy_rise_after << ", energy "
      << s.energy_settled << " after " << o.settle_steps << " steps\n";
  out << "token: " << s.token_steps << " moves from cell " << s.token_start << ", " << s.seam_crossings
      << " crossing" << (s.seam_crossings == 1 ? "" : "s") << " of the former seam, " << s.token_laps
      << " lap" << (s.token_laps == 1 ? "" : "s") << " back to its start, " << s.token_turns << " turn"
      << (s.token_turns == 1 ? "" : "s") << "\n";
  out << "time: fold and surgery " << s.seconds_fold << " s (" << s.surgery_checks << " surgery tries, in "
      << s.reach_checks << " steps checked for an end vertex in reach), after " << s.seconds_after << " s\n";
  return out.str();
}

}  // namespace topocoll
