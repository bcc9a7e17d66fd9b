// The growth scene: one row of Odell cells grown from one cell; when it first holds
// 10^3, 10^4 and 10^5 cells, a window of steps is measured: wall time per mechanics
// step (the same run's baseline) and per division, split into what the division
// patch costs when it divides (match + commit + the daughters' masses and rates) and
// when it finds nothing. Goal: the cost per division flat, within 2x from 10^3 to
// 10^5 cells.
//
//   bench_growth [--sizes 1000,10000,100000] [--window 1000] [--divide-every 50,5] [--threads 1]
#include <cstdio>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/scene/growth_scene.hpp"

using namespace topocoll;

namespace {

struct Window {
  CellId cells = 0;
  std::int64_t steps = 0;
  GrowthStats delta;
};

GrowthStats minus(const GrowthStats& a, const GrowthStats& b) {
  GrowthStats d;
  d.divisions = a.divisions - b.divisions;
  d.division_batches = a.division_batches - b.division_batches;
  d.division_tries = a.division_tries - b.division_tries;
  d.seconds_mechanics = a.seconds_mechanics - b.seconds_mechanics;
  d.seconds_growth = a.seconds_growth - b.seconds_growth;
  d.seconds_division = a.seconds_division - b.seconds_division;
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
  std::string sizes = "1000,10000,100000", every_list = "50,5";
  std::int64_t window = 1000;
  int threads = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--sizes")
      sizes = v;
    else if (k == "--window")
      window = std::stoll(v);
    else if (k == "--divide-every")
      every_list = v;
    else if (k == "--threads")
      threads = std::stoi(v);
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const std::vector<int> targets = bench::parse_ints(sizes);
  std::printf(
      "growth scene from one cell (growth_rate 0.05, paper_euler dt 0.01), %d thread(s); a window of %lld "
      "steps once the row first holds N cells\n",
      threads, static_cast<long long>(window));
  for (int every : bench::parse_ints(every_list)) {
    GrowthOptions o;
    o.divide_every = every;
    o.threads = threads;
    GrowthScene scene(o);
    std::printf("\ndivide_every %d\n", every);
    std::printf("%-8s %8s %10s %8s %12s %12s %12s %12s %10s %s\n", "N", "cells", "divisions", "batches",
                "step [ms]", "div [us]", "batch [ms]", "empty [ms]", "div/step", "");
    std::vector<double> per_division;
    double grow_seconds = 0;
    for (int target : targets) {
      GrowthScene::Run to;
      to.until_cells = target;
      grow_seconds += bench::seconds_of([&] { scene.run(to); });
      const GrowthStats before = scene.stats();
      // The patch's tries with and without divisions, timed one by one.
      double batch_seconds = 0, empty_seconds = 0;
      std::int64_t empty_tries = 0;
      const CellId start = scene.cells();
      for (std::int64_t s = 0; s < window; ++s) {
        const double d0 = scene.stats().seconds_division;
        const std::int64_t tries0 = scene.stats().division_tries;
        const std::int64_t divided = scene.step();
        const double spent = scene.stats().seconds_division - d0;
        if (scene.stats().division_tries == tries0) continue;
        if (divided > 0) {
          batch_seconds += spent;
        } else {
          empty_seconds += spent;
          ++empty_tries;
        }
      }
      const GrowthStats d = minus(scene.stats(), before);
      const double step_ms = 1e3 * d.seconds_mechanics / static_cast<double>(window);
      const double div_us = d.divisions > 0 ? 1e6 * batch_seconds / static_cast<double>(d.divisions) : 0;
      per_division.push_back(div_us);
      std::printf(
          "%-8d %8lld %10lld %8lld %12.3f %12.2f %12.3f %12.3f %10.2f\n", target,
          static_cast<long long>(start), static_cast<long long>(d.divisions),
          static_cast<long long>(d.division_batches), step_ms, div_us,
          d.division_batches > 0 ? 1e3 * batch_seconds / static_cast<double>(d.division_batches) : 0.0,
          empty_tries > 0 ? 1e3 * empty_seconds / static_cast<double>(empty_tries) : 0.0,
          step_ms > 0 ? 1e-3 * div_us / step_ms : 0.0);
    }
    if (per_division.size() >= 2 && per_division.front() > 0) {
      const double ratio = per_division.back() / per_division.front();
      std::printf("per division, %d cells / %d cells: %.2fx (goal <= 2x: %s); whole growth %.1f s\n",
                  targets.back(), targets.front(), ratio, ratio <= 2 ? "met" : "NOT met", grow_seconds);
    }
  }
  return 0;
}
