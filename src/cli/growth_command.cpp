// `topocoll grow`: the growing tissue, a row of Odell cells that grow and divide.

#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"

namespace topocoll::cli {

namespace fs = std::filesystem;

namespace {

struct GrowArgs {
  GrowthOptions growth;
  double dt = GrowthOptions{}.integrator.dt();
  std::string integrator{name(GrowthOptions{}.integrator.integrator)};
  CellId cells = 1000;
  std::int64_t max_steps = 0;
  std::string out;
  std::int64_t frame_every = 500;

  GrowthOptions options() const {
    GrowthOptions o = growth;
    o.integrator.integrator = parse_integrator(integrator);
    o.integrator.set_dt(dt);
    return o;
  }
};

/// A one-line bar on a terminal's stderr, rewritten in place; nothing when stderr
/// is a file or a pipe (logs keep the summary only).

int grow(const GrowArgs& a) {
  GrowthScene scene(a.options());
  GrowthScene::Run run;
  run.until_cells = a.cells;
  run.max_steps = a.max_steps;
  run.series = a.out;
  run.frame_every = a.frame_every;
  run.every = 200;
  const auto t0 = std::chrono::steady_clock::now();
  {
    ProgressLine bar;
    run.progress = [&](const GrowthScene& s) {
      bar.show("growing: " + std::to_string(s.cells()) + " / " + std::to_string(a.cells) + " cells",
               s.mechanics().steps());
    };
    scene.run(run);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Complex& c = scene.complex();
  const GrowthStats& st = scene.stats();
  const bool valid = c.is_valid();
  std::cout << "grow: a row of Odell cells from " << a.growth.initial_cells << ", "
            << name(a.options().integrator.integrator) << " dt=" << a.dt << "\n";
  std::cout << "  " << c.count(2) << " cells after " << scene.mechanics().steps()
            << " steps (t = " << scene.mechanics().time() << "), " << seconds << " s\n";
  std::cout << "  " << st.divisions << " divisions in " << st.division_batches << " batches ("
            << st.division_tries << " tries of the patch)\n";
  describe(c, std::cout);
  std::cout << "  valid: " << (valid ? "yes" : "NO") << ", tissue mass " << scene.mass() << "\n";
  std::cout << "  seconds: mechanics " << st.seconds_mechanics << ", growth " << st.seconds_growth
            << ", division " << st.seconds_division << "\n";
  if (!a.out.empty())
    std::cout << "series: " << fs::absolute(fs::path(a.out).replace_extension(".xdmf")).string()
              << " (open in ParaView)\n";
  const bool reached = a.cells == 0 || c.count(2) >= a.cells;
  if (!reached) std::cout << "did not reach " << a.cells << " cells within " << a.max_steps << " steps\n";
  return valid && reached ? success : failure;
}

}  // namespace

void add_grow(CLI::App& app, Action& action) {
  auto a = std::make_shared<GrowArgs>();
  GrowthOptions& o = a->growth;
  CLI::App* command = add_command(
      app, "grow", "A row of Odell cells grows and divides under the mechanics until it has N cells");
  add_checked(*command, "--cells", a->cells, "stop once the tissue has this many cells", at_least(1));
  add_checked(*command, "--max-steps", a->max_steps, "give up after this many steps (0: no limit)",
              at_least(0));
  add_checked(*command, "--initial", o.initial_cells, "cells of the row at the start", at_least(1));
  add_checked(*command, "--rate", o.growth_rate, "mean relative growth rate per unit time", non_negative());
  add_checked(*command, "--spread", o.rate_spread, "a cell's rate is rate (1 +- spread), drawn at its birth",
              non_negative());
  add_checked(*command, "--division-area", o.division_area, "cells larger than this (in a^2) divide",
              positive());
  add_checked(*command, "--divide-every", o.divide_every, "try the division patch every this many steps",
              at_least(1));
  add_checked(*command, "--grow-every", o.grow_every, "update the rest lengths every this many steps",
              at_least(1));
  add_checked(*command, "--k", o.k, "stiffness of every spring", non_negative());
  add_checked(*command, "--mu", o.mu, "damping of every spring", non_negative());
  add_checked(*command, "--dt", a->dt, "time step", positive());
  add_checked(*command, "--seed", o.seed, "the cells' growth rates and the scheduler's choices", at_least(0));
  add_checked(*command, "--threads", o.threads, "threads (0: every core)", at_least(0));
  command->add_option("--out", a->out, "write the growth to this HDF5 file and its .xdmf")->type_name("FILE");
  add_checked(*command, "--every", a->frame_every, "write a frame every this many steps", at_least(1));
  command->footer(
      "Exit status: 0 success; 1 wrong arguments, a failed run, or the tissue did not reach --cells.");
  command->callback([a, &action] { action = [a] { return grow(*a); }; });
}

}  // namespace topocoll::cli
