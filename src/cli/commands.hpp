#pragma once
// The subcommands of the topocoll command, one registering function each (or each
// group): it adds the subcommand and its options to `app`, and when a command line
// selects it, sets `action` to its run. A new subcommand is one more function here
// and one more entry in main()'s table.
#include "cli/common.hpp"

namespace topocoll::cli {

// scene_commands.cpp: the folding sheet and the tube scene.
void add_demo(CLI::App& app, Action& action);
void add_tube(CLI::App& app, Action& action);
void add_fold(CLI::App& app, Action& action);

// growth_command.cpp: the growing tissue.
void add_grow(CLI::App& app, Action& action);

// sweep_command.cpp: parameter sweeps on Dask (the Python package's).
void add_sweep(CLI::App& app, Action& action);

// collection_commands.cpp: saved topological collections.
void add_info(CLI::App& app, Action& action);
void add_build(CLI::App& app, Action& action);

// mgs_commands.cpp: MGS programs (check, run, repl).
void add_mgs(CLI::App& app, Action& action);

// render_commands.cpp: pictures and movies.
void add_render(CLI::App& app, Action& action);
void add_movie(CLI::App& app, Action& action);

}  // namespace topocoll::cli
