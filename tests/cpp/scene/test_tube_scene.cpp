// The flagship scene end to end: the sheet folds, the surgery closes it when the end
// faces meet, the mechanics goes on, the token goes round the tube.
#include <catch2/catch.hpp>

#include <cmath>

#include "check_complex.hpp"
#include "topocoll/core/error.hpp"
#include "topocoll/scene/fold_scene.hpp"
#include "topocoll/scene/tube_scene.hpp"

using namespace topocoll;
using topocoll::testing::require_valid;

namespace {

std::vector<double> positions(const Complex& c) {
  std::vector<double> out;
  for (const char* n : {"px", "py", "pz"})
    if (c.fields(0).contains(n))
      for (double x : c.field(0, n).values<const double>()) out.push_back(x);
  return out;
}

/// The first step at whose end every end pair is closer than epsilon a.
std::int64_t fold_closure(FoldOptions o) {
  FoldScene f(o);
  return f.run_until_closed(1000000);
}

}  // namespace

TEST_CASE("tube scene: the 20x2 sheet closes into a tube and the token goes round it") {
  TubeOptions o;
  TubeScene scene(o);
  int closed_frames = 0, frames = 0;
  const TubeSummary s = scene.run([&](const TubeScene& t, TubeScene::Phase p) {
    ++frames;
    if (p == TubeScene::Phase::closed) {
      ++closed_frames;
      require_valid(t.complex(), {120, 260, 180, 40});
    }
  });
  // The surgery fires at the first check after the end faces come within epsilon.
  const std::int64_t first = fold_closure(o.fold);
  REQUIRE(first > 0);
  REQUIRE(s.closure_step >= first);
  REQUIRE(s.closure_step < first + o.check_every);
  // Both pairs of end faces at once: the ends meet square.
  REQUIRE(s.merges.size() == 1);
  REQUIRE(s.merges[0].gap < o.fold.epsilon);
  REQUIRE(s.merges[0].pairs == 2);
  REQUIRE(s.merged_pairs == 2);
  REQUIRE(s.before == Counts{126, 267, 182, 40});
  REQUIRE(s.after == Counts{120, 260, 180, 40});
  REQUIRE(s.betti_before == std::vector<CellId>{1, 0, 0, 0});
  REQUIRE(s.betti_after == std::vector<CellId>{1, 1, 0, 0});
  REQUIRE(s.valid_after);
  REQUIRE(s.tube);
  REQUIRE(s.problem.empty());
  // The surgery is tried only in the steps that bring an end vertex within epsilon of
  // its partner, the last ones before the closure.
  REQUIRE(s.reach_checks == s.closure_step);
  REQUIRE(s.surgery_checks >= 1);
  REQUIRE(s.surgery_checks < s.closure_step / 100);
  require_valid(scene.complex(), {120, 260, 180, 40});
  REQUIRE(closed_frames == 1);
  REQUIRE(frames > 2);
  // The merge removes the duplicated seam springs and averages the seam's vertices;
  // what it changes elsewhere (the springs with one end on the seam) is small, and
  // the damped springs only lose energy afterwards.
  const MergeEvent& m = s.merges[0];
  const double E = m.before.total.energy();
  REQUIRE(E > 0);
  INFO("energy before " << E << ", after " << m.after.total.energy() << ", elsewhere " << m.elsewhere);
  REQUIRE(std::abs(m.elsewhere) < 0.05 * E);
  REQUIRE(m.after.total.energy() <= E);
  // The seam's vertices meet moving towards each other: averaging their velocities
  // takes most of their kinetic energy.
  REQUIRE(m.after.seam_kinetic < m.before.seam_kinetic);
  REQUIRE(s.max_energy_rise_after <= 1e-12 * E);
  REQUIRE(s.energy_settled < m.after.total.energy());
  // One lap: 20 moves, one across the seam, back at the start, no turn.
  REQUIRE(s.token_steps == 20);
  REQUIRE(s.seam_crossings == 1);
  REQUIRE(s.token_laps == 1);
  REQUIRE(s.token_turns == 0);
  REQUIRE(describe(s, o).find("Betti (1,1,0,0)") != std::string::npos);
}

TEST_CASE("tube scene: the 2D row of Odell squares closes into a ring") {
  TubeOptions o;
  o.fold.dimension = 2;
  o.fold.nx = 12;
  o.laps = 2;
  TubeScene scene(o);
  const TubeSummary s = scene.run();
  REQUIRE(s.merged_pairs == 1);
  REQUIRE(s.before == Counts{26, 37, 12, 0});
  REQUIRE(s.after == Counts{24, 36, 12, 0});
  REQUIRE(s.betti_after == std::vector<CellId>{1, 1, 0});
  require_valid(scene.complex(), {24, 36, 12, 0});
  REQUIRE(s.token_steps == 24);
  REQUIRE(s.seam_crossings == 2);
  REQUIRE(s.token_laps == 2);
  REQUIRE(s.token_turns == 0);
}

TEST_CASE("tube scene: the same run on 1 and 2 threads") {
  TubeOptions a, b;
  a.fold.threads = 1;
  b.fold.threads = 2;
  a.settle_steps = b.settle_steps = 200;
  TubeScene sa(a), sb(b);
  const TubeSummary ra = sa.run(), rb = sb.run();
  REQUIRE(ra.closure_step == rb.closure_step);
  REQUIRE(ra.merges.size() == rb.merges.size());
  REQUIRE(ra.merges[0].after.total.energy() == rb.merges[0].after.total.energy());
  REQUIRE(positions(sa.complex()) == positions(sb.complex()));
}

TEST_CASE("tube scene: a sheet that has not closed is left open") {
  TubeOptions o;
  o.max_fold_steps = 500;
  TubeScene scene(o);
  const TubeSummary s = scene.run();
  REQUIRE(s.closure_step == -1);
  REQUIRE(s.merged_pairs == 0);
  REQUIRE_FALSE(s.tube);
  REQUIRE(s.problem.find("did not close within 500 steps (0 of 2 pairs") != std::string::npos);
  require_valid(scene.complex(), {126, 267, 182, 40});
  REQUIRE(describe(s, o).find("NOT A TUBE: the sheet did not close") != std::string::npos);
  REQUIRE(s.token_steps == 0);
}

TEST_CASE("tube scene: only the end cells are tagged to meet") {
  for (int dim : {3, 2}) {
    TubeOptions o;
    o.fold.dimension = dim;
    o.fold.nx = 7;
    o.fold.ny = 3;
    TubeScene scene(o);
    const Complex& c = scene.complex();
    const Column& end = c.field(dim - 1, "end");
    const auto& symbols = c.values().symbols();
    const auto px = c.field(0, "px").values<const double>();
    int starts = 0, finishes = 0;
    for (CellId x = 0; x < c.count(dim - 1); ++x) {
      if (!end.present(static_cast<std::size_t>(x))) continue;
      const std::string name =
          symbols.name(Symbol{end.values<const std::int32_t>()[static_cast<std::size_t>(x)]});
      // Every vertex of a tagged cell is on its end of the flat sheet.
      for (Index v : c.incident(dim - 1, x, 0))
        REQUIRE(px[static_cast<std::size_t>(v)] == (name == "start" ? 0.0 : 7.0));
      (name == "start" ? starts : finishes) += 1;
    }
    const int rows = dim == 3 ? 3 : 1;
    REQUIRE(starts == rows);
    REQUIRE(finishes == rows);
  }
}

TEST_CASE("tube scene: bad options and a second run") {
  TubeOptions o;
  o.check_every = 0;
  REQUIRE_THROWS_AS(TubeScene(o), ValueError);
  o = TubeOptions{};
  o.laps = -1;
  REQUIRE_THROWS_AS(TubeScene(o), ValueError);
  o = TubeOptions{};
  o.fold.epsilon = std::nan("");
  REQUIRE_THROWS_AS(TubeScene(o), ValueError);
  o = TubeOptions{};
  o.max_fold_steps = 10;
  TubeScene scene(o);
  scene.run();
  REQUIRE_THROWS_AS(scene.run(), ValueError);
}
