#pragma once
// The threads behind parallel.hpp. A job is n tasks taken one at a time from a shared
// counter, by the calling thread and by up to `threads - 1` pool workers. The caller
// waits only for tasks some thread has taken: a worker the OS has not woken (its core
// busy with another program) takes none, so it holds nobody up. Workers that run out
// of jobs spin briefly, yielding, and then sleep on a futex, so a loaded machine is
// not made to wait on them. Which thread runs a task never changes what it computes.
#include <cstddef>

namespace topocoll::detail {

/// The cores this process may run on (its CPU affinity), at least 1.
int available_cores();

/// Runs task(context, i) for every i of [0, n) on at most `threads` threads, the
/// caller included, and returns once all have finished. Calls from inside a task, or
/// while another thread's job holds the pool, run serially on the caller. The first
/// exception (lowest i) is rethrown on the caller once every task has ended.
void run_tasks(std::size_t n, int threads, void (*task)(void* context, std::size_t i), void* context);

}  // namespace topocoll::detail
