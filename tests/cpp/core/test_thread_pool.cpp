// The thread pool behind parallel.hpp: every task runs once, whichever threads take
// part; errors come back to the caller; nested, concurrent and forked callers work.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel.hpp"
#include "core/thread_pool.hpp"

using namespace topocoll::detail;

namespace {

/// Runs n tasks on `threads` threads and returns how often each ran.
std::vector<int> run_counts(std::size_t n, int threads) {
  std::vector<std::atomic<int>> runs(n);
  parallel_items(n, threads, [&](std::size_t i) { runs[i].fetch_add(1); });
  std::vector<int> counts;
  for (auto& r : runs) counts.push_back(r.load());
  return counts;
}

}  // namespace

TEST_CASE("thread pool: every task runs exactly once, for any thread count") {
  for (int threads : {1, 2, 3, 8})
    for (std::size_t n : {0, 1, 2, 7, 1000}) {
      const std::vector<int> counts = run_counts(n, threads);
      INFO("threads " << threads << ", tasks " << n);
      CHECK(std::all_of(counts.begin(), counts.end(), [](int c) { return c == 1; }));
    }
  CHECK(available_cores() >= 1);
}

TEST_CASE("thread pool: the blocks and sums do not depend on the thread count") {
  const std::size_t n = 10 * parallel_block + 17;
  std::vector<double> terms(n);
  for (std::size_t i = 0; i < n; ++i) terms[i] = 1.0 / static_cast<double>(i + 1);
  const auto sum = [&](int threads) {
    return parallel_sum(n, threads, 0.0, [&](std::size_t b, std::size_t e) {
      double s = 0;
      for (std::size_t i = b; i < e; ++i) s += terms[i];
      return s;
    });
  };
  const double one = sum(1);
  for (int threads : {2, 3, 5}) CHECK(sum(threads) == one);  // bit for bit
}

TEST_CASE("thread pool: the first failing task's exception reaches the caller, after every task ran") {
  for (int threads : {1, 2, 4}) {
    std::atomic<int> ran{0};
    auto body = [&](std::size_t i) {
      ran.fetch_add(1);
      if (i == 3 || i == 9) throw std::runtime_error("task " + std::to_string(i));
    };
    try {
      parallel_items(std::size_t{16}, threads, body);
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()) == "task 3");
    }
    if (threads > 1) CHECK(ran.load() == 16);
    // The pool is usable after a failure.
    CHECK(run_counts(64, threads) == std::vector<int>(64, 1));
  }
}

TEST_CASE("thread pool: a task that runs a parallel loop runs it serially, and completely") {
  std::vector<std::atomic<int>> inner(8 * 100);
  parallel_items(std::size_t{8}, 2, [&](std::size_t i) {
    parallel_items(std::size_t{100}, 2, [&](std::size_t j) { inner[i * 100 + j].fetch_add(1); });
  });
  for (auto& x : inner) CHECK(x.load() == 1);
}

TEST_CASE("thread pool: callers on several threads at once all get their results") {
  std::vector<std::vector<int>> results(4);
  std::vector<std::thread> callers;
  for (std::size_t c = 0; c < results.size(); ++c)
    callers.emplace_back([&, c] {
      for (int round = 0; round < 50; ++round) {
        const std::vector<int> counts = run_counts(97, 2);
        if (counts != std::vector<int>(97, 1)) results[c] = counts;
      }
    });
  for (auto& t : callers) t.join();
  for (const auto& r : results) CHECK(r.empty());
}

TEST_CASE("thread pool: a forked child has a pool of its own") {
  REQUIRE(run_counts(100, 2) == std::vector<int>(100, 1));  // the parent's workers exist
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) _exit(run_counts(1000, 2) == std::vector<int>(1000, 1) ? 0 : 1);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}
