#pragma once
// Applying transformations: match in parallel on the views, pick the matches to
// rewrite, evaluate every replacement on the collection as it was, then write.
//
// Strategies:
//  - maximal_parallel (the paper's): rules in textual order, each on the cells the
//    earlier rules left; a maximal set of non-overlapping matches of each rule is
//    rewritten at once (greedy by a priority hashed from the seed, the step and the
//    match's cells: ties are broken by the seed, not by the order of enumeration);
//    unmatched cells keep their values.
//  - sequential (asynchronous): one match per step, uniformly at random (seeded)
//    among the matches of the first rule that has any.
//  - gillespie: exact stochastic simulation; a rule's propensity is its rate times
//    its number of matches; each step rewrites one match and advances the time by
//    an exponential waiting time.
// Results are identical for any number of threads.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "topocoll/core/renaming.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll {

enum class Strategy { maximal_parallel, sequential, gillespie };
std::string_view name(Strategy s);
/// Every strategy, in declaration order (for front ends that list them).
const std::vector<Strategy>& all_strategies();
Strategy parse_strategy(std::string_view name);

struct ApplyOptions {
  Strategy strategy = Strategy::maximal_parallel;
  std::int64_t iterations = 1;  ///< steps to take; with until_fixpoint, the cap
  bool until_fixpoint = false;  ///< stop after the first step that finds no match
  std::uint64_t seed = 0;
  std::int64_t first_step = 0;              ///< the step number the random streams start from
  int threads = 0;                          ///< 0: every core
  std::map<std::string, Value> parameters;  ///< overrides of the transformation's defaults
  /// Called after every `every` steps and at the end with the steps done so far;
  /// may throw to stop the run (what the last step wrote stays).
  std::function<void(std::int64_t)> progress;
  std::int64_t every = 100;
  /// Caps on what a patch step may grow the complex to: a step that would pass
  /// either stops with ResourceError, the complex left as it was before that step.
  /// max_cells: cells of every dimension together (0: none). max_bytes: the complex's
  /// memory_bytes(), checked as a cell count at the step's bytes per cell (0: half
  /// the machine's physical memory, so that an exploding rule stops before the
  /// kernel's OOM killer stops the process).
  std::int64_t max_cells = 0;
  std::size_t max_bytes = 0;
};

/// The default of ApplyOptions::max_bytes: half the machine's physical memory.
std::size_t default_max_bytes();

struct ApplyResult {
  /// Steps taken: with until_fixpoint, up to and including the first that found no
  /// match; without, `iterations` (steps at a fixpoint change nothing and are not run).
  std::int64_t steps = 0;
  bool fixpoint = false;              ///< the last step found no match
  std::vector<std::int64_t> applied;  ///< matches rewritten, per rule
  double time = 0;                    ///< gillespie: the simulated time elapsed
  /// Patches: the ids the last step that changed the topology changed (see
  /// Renaming: -1 for removed cells, merged cells give their survivor's id); empty
  /// if no step did.
  std::optional<Renaming> renamed;
};

/// Applies `t` (compiled against this complex's fields) to `complex`.
/// Cost per step: O(anchor candidates + rewritten cells); the topology is unchanged, so
/// views are reused.
ApplyResult apply(Complex& complex, const rewrite::CompiledTransformation& t,
                  const ApplyOptions& options = {});

/// Applies a patch. A step matches, chooses (maximal_parallel: a maximal set of
/// matches sharing no cell of a clause that is not kept, ties broken by the seed;
/// sequential: one; gillespie: one, with the patch's rate), evaluates every value on
/// the collection as it was, then commits: the merges of the step as one sewing
/// batch, the other operations as one edit, then the values. A step that fails
/// leaves the complex as it was. `applied` has one entry: matches rewritten.
/// Cost: matching is O(anchor candidates) per step; the commit costs the cells it
/// changes (see Complex::sew and Complex::edit), plus O(cells) array work to derive
/// the view again, and a copy of the complex for a step that both merges and splits
/// (its only way back if the edit after the sewing fails).
ApplyResult apply(Complex& complex, const rewrite::CompiledPatch& patch, const ApplyOptions& options = {});

/// Several transformations, each with its own strategy, in one loop: every step
/// runs each entry whose period divides the step number, in order (the paper lists
/// the mixing of strategies as future work).
class Loop {
 public:
  struct Entry {
    const rewrite::CompiledTransformation* transformation = nullptr;
    const rewrite::CompiledPatch* patch = nullptr;
    ApplyOptions options;  ///< strategy, seed, parameters (iterations is ignored)
    std::int64_t period = 1;
    std::function<void(Complex&, std::int64_t step)> action;  ///< instead of a transformation
  };
  explicit Loop(Complex& complex) : complex_(complex) {}
  Loop& add(const rewrite::CompiledTransformation& t, ApplyOptions options = {}, std::int64_t period = 1);
  Loop& add(const rewrite::CompiledPatch& p, ApplyOptions options = {}, std::int64_t period = 1);
  Loop& add(std::function<void(Complex&, std::int64_t)> action, std::int64_t period = 1);
  /// Runs `steps` steps; returns the matches rewritten per entry.
  std::vector<std::int64_t> run(std::int64_t steps);
  std::int64_t step() const { return step_; }
  double time() const { return time_; }
  Complex& complex() const { return complex_; }

 private:
  Complex& complex_;
  std::vector<Entry> entries_;
  std::int64_t step_ = 0;
  double time_ = 0;
};

}  // namespace topocoll
