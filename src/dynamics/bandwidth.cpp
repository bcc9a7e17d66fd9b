#include "topocoll/dynamics/bandwidth.hpp"

#include <chrono>
#include <vector>

#include "core/parallel.hpp"

namespace topocoll {

double triad_bandwidth(std::size_t doubles, int threads, int repeats) {
  std::vector<double> a(doubles), b(doubles), c(doubles);
  threads = detail::thread_count(threads);
  // First touch by the threads that will use the pages.
  detail::parallel_blocks(doubles, threads, [&](std::size_t s, std::size_t e) {
    for (std::size_t i = s; i < e; ++i) {
      a[i] = 0.0;
      b[i] = 1.0;
      c[i] = 2.0;
    }
  });
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    detail::parallel_blocks(doubles, threads, [&](std::size_t s, std::size_t e) {
      for (std::size_t i = s; i < e; ++i) a[i] = b[i] + 3.0 * c[i];
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 24.0 * static_cast<double>(doubles) / seconds);
  }
  volatile double sink = a[doubles / 2];
  (void)sink;
  return best;
}

}  // namespace topocoll
