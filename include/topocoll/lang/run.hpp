#pragma once
// Running an MGS program: its phrases in order, as the MGS toplevel does. The
// driver level (globals, functions, applications such as T[iter=10](c), builders,
// save) is interpreted; transformations and patches run as compiled plans, so no
// interpretation happens per cell. Collections are updated in place: T(c) applies
// one step to the collection c holds and returns that same collection.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "topocoll/lang/program.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::lang {

struct RunOptions {
  int threads = 0;         ///< engine threads (0: every core); results do not depend on it
  std::uint64_t seed = 0;  ///< the default seed of applications that do not give one
  /// Where print(...) and the results of expression phrases go (default: stdout).
  std::function<void(std::string_view)> print;
  /// Called during long applications with (what, steps done, steps asked; -1 for a
  /// fixpoint); may throw to stop the run (Ctrl-C).
  std::function<void(const std::string&, std::int64_t, std::int64_t)> progress;
  /// Reads the mesh files load(...) does not read itself (it reads topocoll's HDF5
  /// states, .obj and .off): Python passes meshio's reader here. Unset: such a
  /// file is an error naming the formats.
  std::function<Complex(const std::string& path)> load_mesh;
  bool echo_results = false;  ///< print the value of every expression phrase (the toplevel's habit)
  /// run() binds the functions, transformations, patches and GBFs but skips the
  /// phrases that compute (globals, expressions): what `topocoll check --on` needs
  /// before it evaluates the collection to explain the plans on.
  bool declarations_only = false;
};

class Runner {
 public:
  explicit Runner(const Program& program, RunOptions options = {});
  ~Runner();
  Runner(Runner&&) noexcept;
  Runner& operator=(Runner&&) noexcept;
  /// Runs every phrase of the program in order. Errors are SyntaxError (with the
  /// place) or the engine's own exceptions.
  void run();
  /// The toplevel's step: `program` is the one this runner ran extended by new
  /// phrases; runs its phrases from `first` on, keeping the globals bound so far.
  void run_from(const Program& program, std::size_t first);
  /// The names of the globals that hold collections, in the order they were bound.
  std::vector<std::string> collections() const;
  /// The collection global `name` holds; KeyError if it holds none.
  Complex& collection(std::string_view name);
  /// The printed form of a global's value ("" when unbound).
  std::string show(std::string_view name) const;
  /// The lock of callers that share this runner between threads (the runner's own
  /// state; each collection has its own, Complex::caller_mutex). Not taken by the
  /// runner itself: a runner is not thread-safe.
  std::mutex& caller_mutex() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace topocoll::lang
