// `topocoll sweep FILE.toml`: parameter sweeps of the scenes on Dask. The sweep itself
// is the Python package's (topocoll.sweeps; Dask is a Python engine): this command
// runs it with the Python of the environment the command was installed into.
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"

namespace topocoll::cli {

namespace {

struct SweepArgs {
  std::string file, scheduler, out;
  std::int64_t workers = 0;
};

int sweep(const SweepArgs& a) {
  std::vector<std::string> args{a.file};
  if (!a.scheduler.empty()) args.insert(args.end(), {"--scheduler", a.scheduler});
  if (a.workers > 0) args.insert(args.end(), {"--workers", std::to_string(a.workers)});
  if (!a.out.empty()) args.insert(args.end(), {"--out", a.out});
  return run_python_subcommand("sweep", args,
                               "the sweep needs the Python package with Dask: pip install '.[distributed]'");
}

}  // namespace

void add_sweep(CLI::App& app, Action& action) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* command = add_command(
      app, "sweep",
      "Run a parameter sweep of a scene on Dask (an embedded LocalCluster, or --scheduler); print the table");
  command
      ->add_option("FILE", a->file,
                   "the sweep, a TOML file: scene, [grid] or [[runs]], [fixed], out, workers")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--scheduler", a->scheduler,
                      "a Dask scheduler address (default: an embedded LocalCluster)");
  add_checked(*command, "--workers", a->workers, "workers of the embedded LocalCluster (default: every core)",
              at_least(1));
  command->add_option("--out", a->out, "the results table (.h5, .parquet, .csv); overrides the file's 'out'");
  command->callback([a, &action] { action = [a] { return sweep(*a); }; });
}

}  // namespace topocoll::cli
