#pragma once
// A growing tissue: a row of Odell square cells (a 2D epithelium, one cell thick)
// whose cells grow and divide under the mass-spring mechanics, from one cell to as
// many as asked.
//
// Growth. Each cell has a growth rate g_c (face field `rate`), drawn at its birth
// uniformly in growth_rate (1 +- rate_spread) from the scene's seed and the cell's id.
// Its apical and basal edges (edge field `grows`) have rest lengths (edge field L0)
// that grow as dL0/dt = g_c L0; the lateral edges rest at a. Every grow_every steps
// the scene advances L0 over the time elapsed and the springs reload it.
//
// Division. Every divide_every steps the quad_division patch (models) cuts, all at
// once (maximal-parallel), every cell whose area exceeds division_area a^2 across its
// growing edges: their halves rest at half the length (SplitRule::divide), the new
// lateral edge at the mean of the cell's lateral rest lengths. Daughters and
// neighbours stay quads, so the row stays a row: F cells, 3F + 1 edges, 2F + 2 vertices.
//
// Mass. Each cell carries a mass (face field `mass`, cell_mass at the start) that
// grows with it (dm/dt = g_c m: its density stays) and that a division halves
// between the daughters, so a division conserves the tissue's mass; the vertex
// masses m the mechanics reads are the cells' masses shared among their corners (a
// quarter each), recomputed after each growth update and each division.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>

#include "topocoll/complex/complex.hpp"
#include "topocoll/dynamics/mechanics.hpp"

namespace topocoll {

namespace rewrite {
class CompiledPatch;
}

struct GrowthOptions {
  CellId initial_cells = 1;        ///< the row it starts from (>= 1)
  double a = 1.0;                  ///< cell size at the start
  double k = 10.0;                 ///< stiffness of every spring
  double mu = 2.0;                 ///< damping of every spring
  double cell_mass = 1.0;          ///< mass of each initial cell
  double growth_rate = 0.05;       ///< mean relative growth rate of the growing edges, per unit time
  double rate_spread = 0.2;        ///< a cell's rate is growth_rate (1 + spread (2u - 1)), u uniform
  double division_area = 2.0;      ///< cells larger than this (in units of a^2) divide
  std::int64_t grow_every = 10;    ///< steps between two updates of the rest lengths
  std::int64_t divide_every = 50;  ///< steps between two tries of the division patch
  double drag = 0.0;               ///< global viscous drag (off)
  IntegratorOptions integrator;    ///< default paper_euler with dt = 0.01
  std::uint64_t seed = 0;          ///< the cells' rates and the scheduler's choices
  int threads = 0;                 ///< 0: every core; results do not depend on it
  void validate() const;
};

/// Where the time went, and what happened.
struct GrowthStats {
  std::int64_t divisions = 0;         ///< cells divided
  std::int64_t division_batches = 0;  ///< tries of the patch that divided at least one cell
  std::int64_t division_tries = 0;    ///< tries of the patch
  double mass_before_division = 0;    ///< the tissue's mass right before the last batch (a check)
  double seconds_mechanics = 0;       ///< mechanics steps
  double seconds_growth = 0;          ///< rest-length updates and reloads
  double seconds_division = 0;        ///< the patch (match and commit), masses and rates of the daughters
};

class GrowthScene {
 public:
  explicit GrowthScene(const GrowthOptions& options);
  ~GrowthScene();
  GrowthScene(const GrowthScene&) = delete;
  GrowthScene& operator=(const GrowthScene&) = delete;

  Complex& complex() { return *complex_; }
  const Complex& complex() const { return *complex_; }
  Mechanics& mechanics() { return *mechanics_; }
  const Mechanics& mechanics() const { return *mechanics_; }
  const GrowthOptions& options() const { return options_; }
  const GrowthStats& stats() const { return stats_; }

  CellId cells() const { return complex_->count(2); }
  /// The tissue's mass: the sum of the cells' masses, in id order (the vertices' sum too).
  double mass() const;

  /// One mechanics step, then the growth and the division when they are due.
  /// Returns the cells divided in this step.
  std::int64_t step();

  /// What a run does.
  struct Run {
    CellId until_cells = 0;      ///< stop once the tissue has at least this many cells (0: no limit)
    std::int64_t max_steps = 0;  ///< stop after this many steps of this run (0: no limit; one is needed)
    /// Called after every division and every `every` steps; may throw to stop the run.
    std::function<void(const GrowthScene&)> progress;
    std::int64_t every = 100;
    /// An HDF5 time series with its XDMF sidecar ("": none), a frame every
    /// frame_every steps and at the end.
    std::filesystem::path series;
    std::int64_t frame_every = 500;
  };
  /// Steps until a limit of `run` is reached; returns the steps taken.
  std::int64_t run(const Run& run);

 private:
  void grow();
  std::int64_t divide();
  void share_masses();
  void draw_rates(CellId first);

  GrowthOptions options_;
  std::unique_ptr<Complex> complex_;
  std::unique_ptr<Mechanics> mechanics_;
  std::unique_ptr<rewrite::CompiledPatch> division_;
  GrowthStats stats_;
  double grown_until_ = 0;  // the time the rest lengths are grown to
};

}  // namespace topocoll
