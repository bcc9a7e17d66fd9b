// `topocoll sweep FILE.toml`: parameter sweeps of the scenes on Dask. The sweep itself
// is the Python package's (topocoll.sweeps; Dask is a Python engine): this command
// runs it with the Python of the environment the command was installed into.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"

namespace topocoll::cli {

namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string file, scheduler, out;
  std::int64_t workers = 0;
};

/// The python3 beside this executable (a virtual environment's bin/, where pip puts
/// the command), else the one on the PATH.
std::string python_of_this_environment() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path beside = self.parent_path() / "python3";
    if (fs::exists(beside, error)) return beside.string();
  }
  return "python3";
}

int sweep(const SweepArgs& a) {
  std::vector<std::string> args{python_of_this_environment(), "-m", "topocoll", "sweep", a.file};
  if (!a.scheduler.empty()) args.insert(args.end(), {"--scheduler", a.scheduler});
  if (a.workers > 0) args.insert(args.end(), {"--workers", std::to_string(a.workers)});
  if (!a.out.empty()) args.insert(args.end(), {"--out", a.out});
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::cout.flush();
  execvp(argv[0], argv.data());
  std::cerr << "topocoll sweep: error: cannot run " << args[0] << " (" << std::strerror(errno)
            << "): the sweep needs the Python package with Dask: pip install '.[distributed]'\n";
  return failure;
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
