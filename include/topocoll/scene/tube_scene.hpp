#pragma once
// The flagship scene, end to end: the sheet of cubes (or the row of Odell squares)
// folds by apical contraction (FoldScene); the paper's surgery patch, tried every
// `check_every` steps, merges facing end faces whose vertex pairs are all closer than
// epsilon a — all at once when the ends meet square, row by row like a zipper when they
// do not — until the sheet is a closed tube (a ring in 2D); the mechanics goes on on
// the new topology; then the paper's token transformation runs along a row of volumes,
// crosses the former seam and comes back to its start.
//
// The surgery decides when it fires: the scene only says how often it is tried (a
// match costs about as much as a mechanics step on the 20x2 sheet). The token's track
// is the symbol field `value` of the D-cells, laid once the tube is closed: row
// j = 0 is 'cell, the other rows 'wall (3D), so the token runs round the tube.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "topocoll/complex/complex.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/scene/fold_scene.hpp"

namespace topocoll {

namespace rewrite {
class CompiledPatch;
struct PatchMatches;
}  // namespace rewrite

struct TubeOptions {
  FoldOptions fold;                           ///< the sheet and its mechanics (3D 20x2 by default)
  std::int64_t max_fold_steps = 1000000;      ///< give up folding after this many steps
  std::int64_t check_every = 1;               ///< the surgery is tried every this many mechanics steps
  std::int64_t settle_steps = 1000;           ///< mechanics on the closed tube before the token starts
  std::int64_t laps = 1;                      ///< laps of the token round the tube
  std::int64_t mechanics_per_token_step = 1;  ///< mechanics steps between two token moves (>= 0)
  void validate() const;
};

/// Energies at one instant, and the part of the seam (the vertices of the facing
/// end cells being merged, and the springs between them).
struct SeamEnergy {
  Diagnostics total;
  double seam_potential = 0;  ///< springs with both ends on the seam
  double seam_kinetic = 0;    ///< vertices of the seam
};

/// One firing of the surgery: the pairs of facing end cells it merged at once.
struct MergeEvent {
  std::int64_t step = 0;  ///< the mechanics step after which it fired
  double time = 0;
  std::int64_t pairs = 0;  ///< pairs of (D-1)-cells merged
  double gap = 0;          ///< the largest distance of the vertex pairs merged, in units of a
  SeamEnergy before, after;
  /// The energy change the merge does not explain by the seam itself (its springs
  /// merged, its vertices averaged): the springs with one end on the seam, whose
  /// length changes by less than epsilon a.
  double elsewhere = 0;
};

struct TubeSummary {
  /// The step after which the last pair of end cells merged, closing the tube (-1:
  /// it did not close within max_fold_steps).
  std::int64_t closure_step = -1;
  double closure_time = 0;
  std::int64_t merged_pairs = 0;   ///< pairs merged in all (ny for a closed 3D tube, 1 in 2D)
  std::vector<MergeEvent> merges;  ///< the surgery's firings, in order (one when the ends meet at once)
  Counts before{}, after{};        ///< before the first merge, after the last
  std::vector<CellId> betti_before, betti_after;
  bool valid_after = false;
  /// The result is the closed tube: every pair of end cells merged, a valid map with
  /// Betti numbers (1,1,0,0) ((1,1,0) in 2D). When not, `problem` says why and the
  /// scene stops there (no settling, no token).
  bool tube = false;
  std::string problem;
  /// After the closure: the largest rise of the total energy from one step to the
  /// next (the damped springs at constant rest lengths only lose energy), and the
  /// energy at the end of the settling.
  double max_energy_rise_after = 0;
  double energy_settled = 0;
  std::int64_t token_start = -1;    ///< the D-cell the token starts on
  std::int64_t token_steps = 0;     ///< token moves made
  std::int64_t token_laps = 0;      ///< returns to the start cell, moving forward
  std::int64_t seam_crossings = 0;  ///< moves across the former seam (from cell nx - 1 to 0 of the track)
  std::int64_t token_turns = 0;     ///< times the token turned back (an open end): 0 on a closed tube
  double seconds_fold = 0, seconds_after = 0;  ///< folding with the surgery; after the closure
  std::int64_t surgery_checks = 0;             ///< times the surgery was tried
  /// Steps checked for an end vertex within epsilon of its partner (the surgery is
  /// tried only after those where one is).
  std::int64_t reach_checks = 0;
};

class TubeScene {
 public:
  explicit TubeScene(const TubeOptions& options);
  ~TubeScene();
  TubeScene(const TubeScene&) = delete;
  TubeScene& operator=(const TubeScene&) = delete;

  Complex& complex() { return fold_->complex(); }
  const Complex& complex() const { return fold_->complex(); }
  Mechanics& mechanics() { return fold_->mechanics(); }
  const Mechanics& mechanics() const { return fold_->mechanics(); }
  FoldScene& fold() { return *fold_; }
  const TubeOptions& options() const { return options_; }

  /// Where the scene is when a frame is taken.
  enum class Phase { folding, closed, settling, token };
  /// Called every `every` mechanics steps while folding and settling, right after
  /// each firing of the surgery (Phase::closed), after every move of the token, and at
  /// the end; it may throw to stop the run (the exception propagates).
  using Frame = std::function<void(const TubeScene&, Phase)>;

  /// The largest distance, in units of a, between an end vertex not merged yet and
  /// its partner at the other end (0 once the tube is closed): the gap still to close.
  double gap() const;

  /// Runs the whole scene; a second call throws.
  TubeSummary run(const Frame& frame = {}, std::int64_t every = 100);

 private:
  SeamEnergy energy(const std::vector<Index>& seam) const;
  void fold_and_merge(const rewrite::CompiledPatch& surgery, std::int64_t expected, TubeSummary& s,
                      const Frame& frame, std::int64_t every);
  rewrite::PatchMatches fold_until_match(const rewrite::CompiledPatch& surgery, TubeSummary& s,
                                         const Frame& frame, std::int64_t every);
  MergeEvent merge(const rewrite::CompiledPatch& surgery, const rewrite::PatchMatches& found);
  void settle(TubeSummary& s, const Frame& frame, std::int64_t every);
  void token_lap_run(TubeSummary& s, const Frame& frame);
  /// The symbol field `end` of the (D-1)-cells: 'start on those of the end x = 0,
  /// 'finish on those of x = nx a, absent elsewhere.
  void tag_end_cells();
  /// The smallest and the largest distance of the end vertex pairs not merged yet. O(ny).
  std::pair<double, double> open_pair_distances() const;
  static void check_tube(TubeSummary& s, const TubeOptions& o);

  TubeOptions options_;
  std::unique_ptr<FoldScene> fold_;
  /// The end vertex pairs (x = 0, x = nx a) not merged yet, followed through merges.
  std::vector<std::pair<Index, Index>> open_pairs_;
  bool ran_ = false;
};

/// "folding", "closed", "settling", "token".
std::string_view name(TubeScene::Phase phase);

/// The summary as the CLI prints it (several lines).
std::string describe(const TubeSummary& summary, const TubeOptions& options);

}  // namespace topocoll
