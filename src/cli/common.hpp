#pragma once
// What the subcommands of the topocoll command share: how one registers itself,
// the checks of option values, the exit statuses and the description of a complex.
#include <topocoll/topocoll.hpp>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

namespace topocoll::cli {

/// The exit statuses, documented in `topocoll --help`.
enum ExitStatus : int {
  success = 0,
  /// A subcommand's arguments were wrong, or it failed (tube and demo: the sheet did
  /// not close or the token did not finish its laps).
  failure = 1,
  /// No subcommand, or an unknown one.
  no_command = 2,
};

/// A line on stderr rewritten in place, with the steps per second, when stderr is a
/// terminal (nothing otherwise, so that logs stay clean).
class ProgressLine {
 public:
  ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine();
  /// `what`, then the step and the steps per second since the line was made.
  void show(const std::string& what, std::int64_t steps);

 private:
  bool on_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// The run a parsed command line selected; main() calls it once the whole line has
/// parsed, so that an error in a later argument stops the command before it starts.
using Action = std::function<int()>;

/// A subcommand of `parent`. Unknown options and extra arguments are collected
/// rather than thrown, so that main() can name the first one in its message.
CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description);

// Checks of option values. Each one's description is the bound it enforces, which
// add_checked() moves into the option's help ("cells along x (>= 3)").
CLI::Validator at_least(std::int64_t minimum);
CLI::Validator positive();      ///< a finite number > 0
CLI::Validator non_negative();  ///< a finite number >= 0

/// An option bound to `value`, whose help shows its default and the bound `check` states.
template <class T>
CLI::Option* add_checked(CLI::App& command, const std::string& name, T& value, const std::string& help,
                         CLI::Validator check) {
  const std::string bound = check.get_description();
  return command.add_option(name, value, bound.empty() ? help : help + " (" + bound + ")")
      ->check(check.description(""))
      ->capture_default_str();
}

/// Dimension, counts, Betti numbers and fields of `c`, as `info` and `build` print them.
void describe(const Complex& c, std::ostream& out);

/// Replaces this process by `python -m topocoll SUBCOMMAND args...`, for the
/// subcommands the Python package implements (sweep, movie). The interpreter is
/// $TOPOCOLL_PYTHON, else the python3 beside this executable (a virtual environment's
/// bin/, where pip puts the command), else the one on the PATH. Returns only when it
/// cannot start, having said so with `install` as the remedy.
int run_python_subcommand(const std::string& subcommand, const std::vector<std::string>& args,
                          const std::string& install);

}  // namespace topocoll::cli
