#pragma once
// Deterministic data parallelism. Work is cut into fixed-size blocks whose layout
// does not depend on the thread count, and every output element is written by one
// block; reductions combine per-block partials in block order. Results are
// therefore bit-identical for any number of threads. The blocks are taken
// dynamically by the threads of core/thread_pool.hpp, so a thread whose core is busy
// with another program delays nobody but itself.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "core/thread_pool.hpp"

namespace topocoll::detail {

/// Items per block: small enough to balance two cores, large enough that the
/// scheduling cost (~1 us) disappears behind the work.
inline constexpr std::size_t parallel_block = 1024;

/// Threads to use: `requested` > 0, or every core this process may run on for 0.
inline int thread_count(int requested) {
  return requested > 0 ? requested : available_cores();
}

/// Calls body(i) for every i of [0, n) on up to `threads` threads.
template <class Body>
void for_each_task(std::size_t n, int threads, Body& body) {
  run_tasks(n, threads, [](void* context, std::size_t i) { (*static_cast<Body*>(context))(i); }, &body);
}

/// Calls body(begin, end) on blocks of [0, n); serial below one block or with 1 thread.
template <class Body>
void parallel_blocks(std::size_t n, int threads, Body&& body) {
  const std::size_t blocks = (n + parallel_block - 1) / parallel_block;
  if (threads <= 1 || blocks <= 1) {
    if (n > 0) body(std::size_t{0}, n);
    return;
  }
  auto block = [&](std::size_t b) { body(b * parallel_block, std::min(n, (b + 1) * parallel_block)); };
  for_each_task(blocks, threads, block);
}

/// Calls body(i) for every i of [0, n), each a sizeable piece of work (the output of
/// each i must not depend on the others). An exception is rethrown on the calling
/// thread (the one of lowest i when several threw).
template <class Body>
void parallel_items(std::size_t n, int threads, Body&& body) {
  for_each_task(n, threads, body);
}

/// Calls body(chunk, begin, end) for `chunks(n, threads)` contiguous pieces of
/// [0, n), one per thread: for work whose per-item result does not depend on how
/// [0, n) is cut, done by workers that keep scratch across their items.
inline std::size_t chunks(std::size_t n, int threads) {
  return std::max<std::size_t>(
      1, std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), n / 256 + 1));
}
template <class Body>
void parallel_chunks(std::size_t n, int threads, Body&& body) {
  const std::size_t k = chunks(n, threads);
  parallel_items(k, static_cast<int>(k), [&](std::size_t c) { body(c, n * c / k, n * (c + 1) / k); });
}

/// Sum over [0, n) of term(begin, end) per block, combined in block order.
template <class T, class Term>
T parallel_sum(std::size_t n, int threads, T zero, Term&& term) {
  const std::size_t blocks = (n + parallel_block - 1) / parallel_block;
  std::vector<T> partial(std::max<std::size_t>(blocks, 1), zero);
  parallel_blocks(n, threads, [&](std::size_t b, std::size_t e) {
    // Serial calls pass the whole range: split it into the same blocks.
    for (std::size_t s = b; s < e; s += parallel_block)
      partial[s / parallel_block] = term(s, std::min(e, s + parallel_block));
  });
  T total = zero;
  for (const T& p : partial) total += p;
  return total;
}

}  // namespace topocoll::detail
