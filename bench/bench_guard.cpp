// One mechanics step on the n x n fold sheet, timed for each explicit integrator:
// built twice, as bench_guard (the library's kernels, which check every value they
// write for NaN and infinity) and as bench_guard_unchecked (the same kernel sources
// compiled with TOPOCOLL_UNCHECKED_KERNELS). bench/bench_guard.py runs the two in
// turn and prints what the check costs.
//
//   bench_guard [--size 1000] [--steps 20] [--rounds 5] [--threads 1] [--integrators a,b]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "topocoll/scene/fold_scene.hpp"

using namespace topocoll;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  int size = 1000, steps = 20, rounds = 5, threads = 1;
  std::vector<std::string> integrators = {"paper_euler", "symplectic_euler", "verlet", "rk4"};
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--rounds")) rounds = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--integrators")) {
      integrators.clear();
      for (char* t = std::strtok(argv[++i], ","); t; t = std::strtok(nullptr, ","))
        integrators.emplace_back(t);
    }
  }
#ifdef TOPOCOLL_UNCHECKED_KERNELS
  const char* variant = "unchecked";
#else
  const char* variant = "checked";
#endif
  for (const std::string& name : integrators) {
    FoldOptions o;
    o.nx = size;
    o.ny = size;
    o.integrator.integrator = parse_integrator(name);
    o.integrator.set_dt(0.001);
    o.threads = threads;
    FoldScene scene(o);
    Mechanics& m = scene.mechanics();
    Mechanics::Run warm;
    warm.max_steps = 3;
    m.run(warm);
    std::vector<double> per_step;
    for (int r = 0; r < rounds; ++r) {
      Mechanics::Run run;
      run.max_steps = m.steps() + steps;
      const auto t0 = std::chrono::steady_clock::now();
      m.run(run);
      per_step.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                         steps);
    }
    // The tab-separated line bench_guard.py reads.
    std::printf("%s\t%s\t%d\t%.6g\n", variant, name.c_str(), size, median(per_step));
  }
  return 0;
}
