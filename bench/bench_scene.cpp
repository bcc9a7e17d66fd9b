// The flagship scene end to end (fold, surgery, mechanics on the tube, the token's
// lap; no output files): wall time, beside the fold alone measured in the same run
// (the same mechanics until the ends meet, FoldScene::run_until_closed with its
// built-in gap test), so that the ratio shows what the surgery checks, the surgery and
// the token add. Goal: the 20x2 scene in under 0.2 s.
//
//   bench_scene [--sizes 20x2] [--repeats 5] [--check-every 1,10] [--threads 1]
//               [--scale-sizes 20x2,100x10,316x316,1000x1000] [--scale-steps 20]
// (larger sheets close much later: 40x4 at step 185455, some 3 s of mechanics.)
//
// Second table, at scale: for each sheet, in a child process of its own, the scene's
// per-step costs without running it to the closure (which takes 10^5 steps and more on
// wide sheets, docs/scene.md): a fold step, the reach test the scene makes every step
// (TubeScene::gap, the same O(ny) loop over the end vertex pairs), one try of the
// surgery kept to the ends (what a step costs once an end vertex is in reach), the
// peak memory beside the complex and the springs; and one move of the token on the
// closed ring of the same cells (closed_ring_of_cubes: the tube the scene ends with).
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/springs.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"
#include "topocoll/scene/fold_scene.hpp"
#include "topocoll/scene/tube_scene.hpp"

using namespace topocoll;

namespace {

/// Median seconds of one move of the paper's token round row j = 0 of the closed ring
/// of nx x ny cubes (as the scene sets it up: 'cell on the row, 'wall elsewhere).
double token_move_seconds(std::int64_t nx, std::int64_t ny, int threads) {
  Complex ring = closed_ring_of_cubes(nx, ny);
  SymbolTable& symbols = ring.values().symbols();
  const Symbol cell = symbols.intern("cell"), wall = symbols.intern("wall"), back = symbols.intern("back"),
               token = symbols.intern("token");
  Column& value = ring.fields(3).add("value", FieldType::symbol());
  for (CellId x = 0; x < ring.count(3); ++x)
    value.write_symbol(static_cast<std::size_t>(x), x % ny ? wall.id : cell.id);
  value.write_symbol(0, back.id);
  value.write_symbol(static_cast<std::size_t>(ny), token.id);
  const rewrite::CompiledTransformation move(models::token(3, 2), ring);
  ApplyOptions once;
  once.threads = threads;
  apply(ring, move, once);
  std::vector<double> moves;
  for (int k = 0; k < 21; ++k) moves.push_back(bench::seconds_of([&] { apply(ring, move, once); }));
  return bench::median(moves);
}

/// One row of the at-scale table, printed by the child that measured it.
void scale_row(std::int64_t nx, std::int64_t ny, int threads, int steps) {
  TubeOptions o;
  o.fold.nx = nx;
  o.fold.ny = ny;
  o.fold.threads = threads;
  TubeScene scene(o);
  Mechanics& m = scene.mechanics();
  Mechanics::Run one;
  one.max_steps = 1;
  m.run(one);  // warm: the springs compiled, pages touched
  m.run(one);
  std::vector<double> step, reach, tries;
  for (int k = 0; k < steps; ++k) step.push_back(bench::seconds_of([&] { m.run(one); }));
  volatile double sink = 0;
  for (int k = 0; k < 201; ++k) reach.push_back(bench::seconds_of([&] { sink = sink + scene.gap(); }));
  const rewrite::CompiledPatch surgery(
      models::surgery(3, o.fold.epsilon * o.fold.a, 0, {"end", "start", "finish"}), scene.complex());
  std::size_t found = 0;
  for (int k = 0; k < 5; ++k)
    tries.push_back(bench::seconds_of([&] { found = surgery.match(scene.complex(), {}, threads).size(); }));
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const double peak = static_cast<double>(u.ru_maxrss) * 1024.0;
  const double complex_bytes = static_cast<double>(scene.complex().memory_bytes());
  const double spring_bytes = static_cast<double>(m.network().bytes());
  const double t_step = bench::median(step), t_reach = bench::median(reach), t_try = bench::median(tries);
  const double t_token = token_move_seconds(nx, ny, threads);
  std::printf("%-10s %9lld %11.3f %11.2f %8.5f %11.2f %8.3f %6zu %9.0f %9.0f %9.0f %7.2f %7.2f %9.1f\n",
              (std::to_string(nx) + "x" + std::to_string(ny)).c_str(), static_cast<long long>(nx * ny),
              1e3 * t_step, 1e6 * t_reach, t_reach / t_step, 1e3 * t_try, t_try / t_step, found,
              complex_bytes / 1e6, spring_bytes / 1e6, peak / 1e6, peak / complex_bytes,
              peak / (complex_bytes + spring_bytes), 1e6 * t_token);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "20x2", checks = "1,10", scale_sizes = "20x2,100x10,316x316,1000x1000";
  int repeats = 5, threads = 1, scale_steps = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--sizes")
      sizes = v;
    else if (k == "--repeats")
      repeats = std::stoi(v);
    else if (k == "--check-every")
      checks = v;
    else if (k == "--threads")
      threads = std::stoi(v);
    else if (k == "--scale-sizes")
      scale_sizes = v;
    else if (k == "--scale-steps")
      scale_steps = std::stoi(v);
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  std::printf(
      "flagship scene end to end (fold + surgery + %s settle + one token lap), no output files; medians of "
      "%d, %d thread(s)\n",
      "1000-step", repeats, threads);
  std::printf("%-8s %-6s %10s %12s %12s %8s %10s %8s %8s  %s\n", "sheet", "check", "closure", "scene [s]",
              "fold [s]", "ratio", "checks", "firings", "laps", "goal");
  for (auto [nx, ny] : bench::parse_sizes(sizes)) {
    FoldOptions f;
    f.nx = nx;
    f.ny = ny;
    f.threads = threads;
    std::int64_t fold_closure = 0;
    // In this process (no memory is measured): a forked child runs these 20-40%
    // slower on the VM, the first touches of its pages.
    std::vector<double> times;
    for (int r = 0; r < repeats; ++r) {
      FoldScene scene(f);
      times.push_back(bench::seconds_of([&] { scene.run_until_closed(1000000); }));
    }
    const double fold = bench::median(times);
    {
      FoldScene scene(f);
      fold_closure = scene.run_until_closed(1000000);
    }
    for (int every : bench::parse_ints(checks)) {
      TubeOptions o;
      o.fold = f;
      o.check_every = every;
      TubeSummary s;
      times.clear();
      for (int r = 0; r < repeats; ++r) {
        TubeScene scene(o);
        times.push_back(bench::seconds_of([&] { scene.run(); }));
      }
      const double t = bench::median(times);
      {
        TubeScene scene(o);
        s = scene.run();
      }
      const bool small = nx == 20 && ny == 2;
      std::printf("%-8s %-6d %10lld %12.4f %12.4f %8.2f %10lld %8zu %8lld  %s\n",
                  (std::to_string(nx) + "x" + std::to_string(ny)).c_str(), every,
                  static_cast<long long>(s.closure_step), t, fold, t / fold,
                  static_cast<long long>(s.surgery_checks), s.merges.size(),
                  static_cast<long long>(s.token_laps),
                  small ? (t < 0.2 ? "< 0.2 s: met" : "< 0.2 s: NOT met") : "-");
    }
    std::printf("  (the fold alone closes at step %lld by its gap test)\n",
                static_cast<long long>(fold_closure));
  }
  if (scale_sizes.empty()) return 0;
  std::printf(
      "\nat scale: per-step costs of the scene (defaults, %d thread(s)); medians of %d fold steps, 201 reach "
      "tests, 5 "
      "tries;\n  reach = the O(ny) test of the end vertex pairs made every step; try = one match of the "
      "surgery kept "
      "to\n  the ends (made only in steps where an end vertex is in reach); peak = the child's VmHWM\n",
      threads, scale_steps);
  std::printf("%-10s %9s %11s %11s %8s %11s %8s %6s %9s %9s %9s %7s %7s\n", "sheet", "cubes", "step ms",
              "reach us", "r/step", "try ms", "t/step", "found", "cx MB", "springs", "peak MB", "p/cx",
              "p/(c+s)");
  for (auto [nx, ny] : bench::parse_sizes(scale_sizes)) {
    std::fflush(stdout);  // the child must not print the parent's buffer again
    bench::in_child([&, nx = nx, ny = ny] {
      scale_row(nx, ny, threads, scale_steps);
      return 0.0;
    });
  }
  std::printf(
      "goal: the check tried every step <= 10%% of a mechanics step at every size (r/step); peak <= 1.3x "
      "the sheet\n");
  return 0;
}
