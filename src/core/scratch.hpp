#pragma once
// Buffers kept per thread across calls. A simulation applies the same
// transformations step after step; taking its big buffers (matches, staged values)
// from here means they are allocated, faulted in and zeroed once, not every step.
// A buffer is handed out with its old size and contents: callers size it with
// `at_least`, which grows but never shrinks (nor zeroes what it keeps).
#include <cstddef>
#include <utility>
#include <vector>

namespace topocoll::detail {

template <class T>
class ScratchPool {
 public:
  /// Keeps at most this many bytes per thread and element type.
  static constexpr std::size_t limit_bytes = std::size_t{512} << 20;

  static std::vector<T> take() {
    auto& pool = buffers();
    if (pool.empty()) return {};
    std::vector<T> v = std::move(pool.back());
    pool.pop_back();
    held() -= v.capacity() * sizeof(T);
    return v;
  }

  static void give(std::vector<T>&& v) {
    const std::size_t bytes = v.capacity() * sizeof(T);
    if (bytes == 0 || held() + bytes > limit_bytes) return;  // freed instead
    held() += bytes;
    buffers().push_back(std::move(v));
  }

 private:
  static std::vector<std::vector<T>>& buffers() {
    thread_local std::vector<std::vector<T>> pool;
    return pool;
  }
  static std::size_t& held() {
    thread_local std::size_t bytes = 0;
    return bytes;
  }
};

/// A pooled vector for the lifetime of a scope.
template <class T>
class Scratch {
 public:
  Scratch() : v_(ScratchPool<T>::take()) {}
  ~Scratch() { ScratchPool<T>::give(std::move(v_)); }
  Scratch(Scratch&& other) noexcept : v_(std::move(other.v_)) {}
  Scratch& operator=(Scratch&& other) noexcept {
    std::swap(v_, other.v_);
    return *this;
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  /// At least n elements (old contents kept, new ones value-initialised).
  T* at_least(std::size_t n) {
    if (v_.size() < n) v_.resize(n);
    return v_.data();
  }
  std::vector<T>& vector() { return v_; }
  const std::vector<T>& vector() const { return v_; }

 private:
  std::vector<T> v_;
};

}  // namespace topocoll::detail
