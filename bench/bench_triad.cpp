// A STREAM-like triad (a = b + s c): the memory bandwidth of this machine, measured in
// the same run as a benchmark, is the roofline of a memory-bound kernel.
//   bench_triad [doubles] [threads] [repeats]   prints the best bandwidth in bytes/s
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/parallel.hpp"

namespace {

double triad_bandwidth(std::size_t doubles, int threads, int repeats) {
  using topocoll::detail::parallel_blocks;
  std::vector<double> a(doubles), b(doubles), c(doubles);
  threads = topocoll::detail::thread_count(threads);
  // First touch by the threads that will use the pages.
  parallel_blocks(doubles, threads, [&](std::size_t s, std::size_t e) {
    for (std::size_t i = s; i < e; ++i) {
      a[i] = 0.0;
      b[i] = 1.0;
      c[i] = 2.0;
    }
  });
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    parallel_blocks(doubles, threads, [&](std::size_t s, std::size_t e) {
      for (std::size_t i = s; i < e; ++i) a[i] = b[i] + 3.0 * c[i];
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 24.0 * static_cast<double>(doubles) / seconds);
  }
  volatile double sink = a[doubles / 2];
  (void)sink;
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const long doubles = argc > 1 ? std::atol(argv[1]) : 40'000'000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  if (doubles <= 0 || threads < 0 || repeats <= 0) {
    std::fprintf(stderr, "usage: bench_triad [doubles > 0] [threads >= 0] [repeats > 0]\n");
    return 2;
  }
  std::printf("%.6e\n", triad_bandwidth(static_cast<std::size_t>(doubles), threads, repeats));
  return 0;
}
