// The flagship scene end to end (fold, surgery, mechanics on the tube, the token's
// lap; no output files): wall time, beside the fold alone measured in the same run
// (the same mechanics until the ends meet, FoldScene::run_until_closed with its
// built-in gap test), so that the ratio shows what the surgery checks, the surgery and
// the token add. Goal: the 20x2 scene in under 0.2 s.
//
//   bench_scene [--sizes 20x2] [--repeats 5] [--check-every 1,10] [--threads 1]
// (larger sheets close much later: 40x4 at step 185455, some 3 s of mechanics.)
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/scene/fold_scene.hpp"
#include "topocoll/scene/tube_scene.hpp"

using namespace topocoll;

int main(int argc, char** argv) {
  std::string sizes = "20x2", checks = "1,10";
  int repeats = 5, threads = 1;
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
  return 0;
}
