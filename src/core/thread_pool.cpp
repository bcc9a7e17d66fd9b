#include "core/thread_pool.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace topocoll::detail {

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
}

namespace {

using Task = void (*)(void*, std::size_t);

// The parallel regions of one mechanics step follow each other within microseconds:
// a thread that has just finished spins this long (yielding its core to anyone who
// wants it) before it sleeps, so back-to-back regions do not pay a wake-up each.
constexpr auto spin_time = std::chrono::microseconds(50);
// Workers beyond this many are not started, whatever a caller asks for.
constexpr int max_workers = 255;

thread_local bool inside_task = false;

/// Waits until done() holds: yielding for spin_time, then sleeping on `word` (whose
/// value changes, with a notify, whenever done() may have become true).
template <class Done>
void wait_on(const std::atomic<std::uint32_t>& word, Done&& done) {
  const auto until = std::chrono::steady_clock::now() + spin_time;
  while (!done()) {
    const std::uint32_t seen = word.load(std::memory_order_acquire);
    if (done()) return;
    if (std::chrono::steady_clock::now() < until)
      std::this_thread::yield();
    else
      word.wait(seen, std::memory_order_acquire);
  }
}

/// One call of run_tasks. Shared with the workers that took part, so a worker that
/// wakes after the job ended finds it exhausted instead of reading a dead one.
struct Job {
  Task task = nullptr;
  void* context = nullptr;
  std::size_t n = 0;
  int max_helpers = 0;
  std::atomic<std::size_t> next{0};
  std::atomic<int> helpers{0};
  std::atomic<std::uint32_t> finished{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  std::size_t error_index = 0;

  /// Runs tasks until none is left to take.
  void take_tasks() {
    for (std::size_t i = next.fetch_add(1, std::memory_order_relaxed); i < n;
         i = next.fetch_add(1, std::memory_order_relaxed)) {
      try {
        task(context, i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error || i < error_index) {
          error = std::current_exception();
          error_index = i;
        }
      }
      if (finished.fetch_add(1, std::memory_order_acq_rel) + 1 == n) finished.notify_all();
    }
  }
};

class Pool {
 public:
  /// Serializes jobs: one caller at a time owns the workers.
  std::mutex owner;

  void run(const std::shared_ptr<Job>& job) {
    grow(job->max_helpers);
    {
      const std::lock_guard<std::mutex> lock(current_mutex_);
      current_ = job;
    }
    epoch_.fetch_add(1, std::memory_order_release);
    epoch_.notify_all();
    job->take_tasks();
    wait_on(job->finished, [&] { return job->finished.load(std::memory_order_acquire) == job->n; });
    const std::lock_guard<std::mutex> lock(current_mutex_);
    current_.reset();
  }

 private:
  void grow(int helpers) {
    const int wanted = std::min(helpers, max_workers);
    while (static_cast<int>(workers_) < wanted) {
      std::thread([this] { work(); }).detach();
      ++workers_;
    }
  }

  void work() {
    inside_task = true;  // a task that calls run_tasks runs it serially
    std::uint32_t seen = epoch_.load(std::memory_order_acquire);
    for (;;) {
      wait_on(epoch_, [&] { return epoch_.load(std::memory_order_acquire) != seen; });
      seen = epoch_.load(std::memory_order_acquire);
      std::shared_ptr<Job> job;
      {
        const std::lock_guard<std::mutex> lock(current_mutex_);
        job = current_;
      }
      if (job && job->helpers.fetch_add(1, std::memory_order_relaxed) < job->max_helpers) job->take_tasks();
    }
  }

  std::atomic<std::uint32_t> epoch_{0};
  std::mutex current_mutex_;
  std::shared_ptr<Job> current_;
  std::size_t workers_ = 0;  // detached, and never stopped: they sleep when idle
};

// Never destroyed: detached workers may still be asleep in it at exit.
Pool* the_pool = nullptr;
std::mutex pool_mutex;
std::once_flag fork_handler;

Pool& pool() {
  std::call_once(fork_handler, [] {
    // A forked child has none of the workers: it starts a pool of its own (the old
    // one is left behind, unreachable from the child's threads).
    pthread_atfork([] { pool_mutex.lock(); }, [] { pool_mutex.unlock(); },
                   [] {
                     the_pool = nullptr;
                     pool_mutex.unlock();
                   });
  });
  const std::lock_guard<std::mutex> lock(pool_mutex);
  if (!the_pool) the_pool = new Pool;
  return *the_pool;
}

void run_serially(std::size_t n, Task task, void* context) {
  for (std::size_t i = 0; i < n; ++i) task(context, i);
}

}  // namespace

void run_tasks(std::size_t n, int threads, Task task, void* context) {
  if (threads <= 1 || n <= 1 || inside_task) return run_serially(n, task, context);
  Pool& p = pool();
  const std::unique_lock<std::mutex> owner(p.owner, std::try_to_lock);
  if (!owner.owns_lock() || n >= UINT32_MAX) return run_serially(n, task, context);
  auto job = std::make_shared<Job>();
  job->task = task;
  job->context = context;
  job->n = n;
  job->max_helpers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads - 1), n - 1));
  inside_task = true;
  try {
    p.run(job);
  } catch (...) {
    inside_task = false;
    throw;
  }
  inside_task = false;
  if (job->error) std::rethrow_exception(job->error);
}

}  // namespace topocoll::detail
