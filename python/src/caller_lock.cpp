#include "caller_lock.hpp"

#include <algorithm>
#include <optional>

namespace topocoll::python {

namespace {

// The caller locks this thread holds or may use (a permit), one entry per taking.
thread_local std::vector<std::mutex*> held_here;

bool held_by_this_thread(const std::mutex* m) {
  return std::find(held_here.begin(), held_here.end(), m) != held_here.end();
}

void forget(const std::mutex* m) {
  const auto it = std::find(held_here.rbegin(), held_here.rend(), m);
  if (it != held_here.rend()) held_here.erase(std::next(it).base());
}

bool try_lock_all(const std::vector<std::mutex*>& mutexes) {
  for (std::size_t i = 0; i < mutexes.size(); ++i) {
    if (mutexes[i]->try_lock()) continue;
    for (std::size_t j = 0; j < i; ++j) mutexes[j]->unlock();
    return false;
  }
  return true;
}

}  // namespace

void CallerLock::take(std::vector<std::mutex*> mutexes) {
  std::erase_if(mutexes, [](const std::mutex* m) { return held_by_this_thread(m); });
  // One order for every multi-lock taking: two callers never wait on each other.
  std::sort(mutexes.begin(), mutexes.end());
  mutexes.erase(std::unique(mutexes.begin(), mutexes.end()), mutexes.end());
  if (mutexes.empty()) return;
  if (!try_lock_all(mutexes)) {
    std::optional<pybind11::gil_scoped_release> release;
    if (PyGILState_Check() != 0) release.emplace();
    for (std::mutex* m : mutexes) m->lock();
  }
  for (std::mutex* m : mutexes) {
    held_here.push_back(m);
    taken_.push_back(m);
  }
}

CallerLock::~CallerLock() {
  for (auto it = taken_.rbegin(); it != taken_.rend(); ++it) {
    forget(*it);
    (*it)->unlock();
  }
}

CallbackPermit::CallbackPermit(const Complex& complex) : mutex_(&complex.caller_mutex()) {
  held_here.push_back(mutex_);
}

CallbackPermit::~CallbackPermit() {
  forget(mutex_);
}

void take_runner(CallerLock& lock, lang::Runner& runner) {
  lock.take({&runner.caller_mutex()});
  std::vector<std::mutex*> collections;
  for (const std::string& name : runner.collections())
    collections.push_back(&runner.collection(name).caller_mutex());
  lock.take(std::move(collections));
}

}  // namespace topocoll::python
