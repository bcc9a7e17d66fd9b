#pragma once
// One Python call at a time per complex. The binding releases the GIL while the
// engine runs, and a complex is not thread-safe: two threads stepping mechanics on one
// complex while a third removes its cells would corrupt the heap. Every call that
// reaches a complex (as an argument, or through the object that works on it:
// Mechanics, a scene, a Loop, an MGS runner) holds the complex's caller lock for the
// whole call, taken when pybind11 converts the argument (the casters below). Calls on
// distinct complexes stay parallel.
#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <vector>

#include "topocoll/topocoll.hpp"

namespace topocoll::python {

/// Holds caller locks for the calling thread until destroyed. A lock this thread
/// already holds is not taken again: a Python callback that the engine calls on the
/// thread that started the call (progress, actions) may use the complex. Waiting for
/// a lock another thread holds is done with the GIL released, so that thread can
/// finish (its callbacks need the GIL).
class CallerLock {
 public:
  CallerLock() = default;
  explicit CallerLock(std::vector<std::mutex*> mutexes) { take(std::move(mutexes)); }
  ~CallerLock();
  CallerLock(const CallerLock&) = delete;
  CallerLock& operator=(const CallerLock&) = delete;

  /// Takes these locks too (in address order, all or none held while waiting).
  void take(std::vector<std::mutex*> mutexes);

 private:
  std::vector<std::mutex*> taken_;
};

/// While alive, the calling thread may use `complex` without its lock: a callback
/// (a Python guard or right-hand side) that an operation holding the lock runs on a
/// worker thread, while that operation waits for it.
class CallbackPermit {
 public:
  explicit CallbackPermit(const Complex& complex);
  ~CallbackPermit();
  CallbackPermit(const CallbackPermit&) = delete;
  CallbackPermit& operator=(const CallbackPermit&) = delete;

 private:
  std::mutex* mutex_;
};

/// The caller locks of an object that works on complexes.
inline std::vector<std::mutex*> caller_mutexes(const Complex& c) {
  return {&c.caller_mutex()};
}
inline std::vector<std::mutex*> caller_mutexes(const Mechanics& m) {
  return caller_mutexes(m.complex());
}
inline std::vector<std::mutex*> caller_mutexes(const Loop& l) {
  return caller_mutexes(l.complex());
}
inline std::vector<std::mutex*> caller_mutexes(const FoldScene& s) {
  return caller_mutexes(s.complex());
}
inline std::vector<std::mutex*> caller_mutexes(const TubeScene& s) {
  return caller_mutexes(s.complex());
}
inline std::vector<std::mutex*> caller_mutexes(const GrowthScene& s) {
  return caller_mutexes(s.complex());
}

/// An MGS runner's lock and then those of its collections (read under the first).
void take_runner(CallerLock& lock, lang::Runner& runner);

}  // namespace topocoll::python

namespace pybind11::detail {

/// A bound class whose loaded argument holds its caller locks until the call returns.
template <class T>
class locking_caster : public type_caster_base<T> {
 public:
  bool load(handle src, bool convert) {
    if (!type_caster_base<T>::load(src, convert)) return false;
    if (this->value != nullptr) {
      lock_ = std::make_unique<topocoll::python::CallerLock>();
      take(*static_cast<T*>(this->value));
    }
    return true;
  }

 private:
  void take(T& object) {
    if constexpr (std::is_same_v<T, topocoll::lang::Runner>)
      topocoll::python::take_runner(*lock_, object);
    else
      lock_->take(topocoll::python::caller_mutexes(object));
  }
  std::unique_ptr<topocoll::python::CallerLock> lock_;
};

template <>
class type_caster<topocoll::Complex> : public locking_caster<topocoll::Complex> {};
template <>
class type_caster<topocoll::Mechanics> : public locking_caster<topocoll::Mechanics> {};
template <>
class type_caster<topocoll::Loop> : public locking_caster<topocoll::Loop> {};
template <>
class type_caster<topocoll::FoldScene> : public locking_caster<topocoll::FoldScene> {};
template <>
class type_caster<topocoll::TubeScene> : public locking_caster<topocoll::TubeScene> {};
template <>
class type_caster<topocoll::GrowthScene> : public locking_caster<topocoll::GrowthScene> {};
template <>
class type_caster<topocoll::lang::Runner> : public locking_caster<topocoll::lang::Runner> {};

}  // namespace pybind11::detail
