#pragma once
// How much of the calling thread's stack a recursion may take. The interpreter of
// MGS drivers recurses for calls outside tail position; it stops with an error
// before the stack runs out, whatever the thread's stack size (a Python worker
// thread may have far less than the main thread's 8 MiB).
#include <pthread.h>

#include <cstddef>
#include <cstdint>

namespace topocoll::lang::detail {

class StackGuard {
 public:
  StackGuard() : base_(here()) {
    std::size_t size = std::size_t{1} << 20;  // assumed when the system cannot say
    pthread_attr_t attr;
    if (pthread_getattr_np(pthread_self(), &attr) == 0) {
      pthread_attr_getstacksize(&attr, &size);
      pthread_attr_destroy(&attr);
    }
    // Half of it, leaving room for the engine's own frames and the error path.
    budget_ = size / 2;
  }
  /// Whether the frames below the guard's creation take more than the budget.
  bool exhausted() const {
    const std::uintptr_t now = here();
    return (base_ > now ? base_ - now : now - base_) > budget_;
  }

 private:
  static std::uintptr_t here() { return reinterpret_cast<std::uintptr_t>(__builtin_frame_address(0)); }
  std::uintptr_t base_;
  std::size_t budget_;
};

}  // namespace topocoll::lang::detail
