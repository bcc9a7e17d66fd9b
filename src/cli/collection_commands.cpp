// `topocoll info` and `topocoll build`: saved topological collections.
#include "cli/commands.hpp"

#include <iostream>
#include <memory>

namespace topocoll::cli {

namespace {

/// The arguments of `build KIND`: its sizes (one or two), the cell size and the file.
struct BuildArgs {
  CellId first = 0, second = 0;
  double a = 1.0;
  std::string out;
};

int write_built(const Complex& c, const std::string& out) {
  save(c, out);
  std::cout << "wrote " << out << "\n";
  describe(c, std::cout);
  return success;
}

using OneSize = Complex (*)(CellId, double);
using TwoSizes = Complex (*)(CellId, CellId, double);

/// `build KIND SIZE...`: the size names are the builder's; the builder checks the
/// bounds that depend on more than one argument.
CLI::App* add_kind(CLI::App& build, const std::string& kind, const std::string& description, BuildArgs& a) {
  CLI::App* command = add_command(build, kind, description);
  add_checked(*command, "--a", a.a, "cell size", positive());
  command->add_option("--out", a.out, "the HDF5 file written")->type_name("FILE")->required();
  return command;
}

void add_two_sizes(CLI::App& build, Action& action, const std::string& kind, const std::string& description,
                   const char* first, const char* second, CellId minimum, TwoSizes builder) {
  auto a = std::make_shared<BuildArgs>();
  CLI::App* command = add_kind(build, kind, description, *a);
  add_checked(*command, first, a->first, "cells", at_least(minimum))->required()->default_str("");
  add_checked(*command, second, a->second, "cells across", at_least(1))->required()->default_str("");
  command->callback([a, builder, &action] {
    action = [a, builder] { return write_built(builder(a->first, a->second, a->a), a->out); };
  });
}

void add_one_size(CLI::App& build, Action& action, const std::string& kind, const std::string& description,
                  const char* size, CellId minimum, OneSize builder) {
  auto a = std::make_shared<BuildArgs>();
  CLI::App* command = add_kind(build, kind, description, *a);
  add_checked(*command, size, a->first, "cells", at_least(minimum))->required()->default_str("");
  command->callback([a, builder, &action] {
    action = [a, builder] { return write_built(builder(a->first, a->a), a->out); };
  });
}

int info(const std::string& file) {
  Complex c = load(file);
  std::cout << file << ":\n";
  describe(c, std::cout);
  return success;
}

}  // namespace

void add_info(CLI::App& app, Action& action) {
  auto file = std::make_shared<std::string>();
  CLI::App* command = add_command(app, "info", "Describe a saved topological collection");
  command->add_option("FILE", *file, "an HDF5 file written by topocoll")
      ->required()
      ->check(CLI::ExistingFile);
  command->callback([file, &action] { action = [file] { return info(*file); }; });
}

void add_build(CLI::App& app, Action& action) {
  CLI::App* build = add_command(app, "build", "Build a complex and save it");
  build->require_subcommand(1);
  add_two_sizes(*build, action, "sheet", "NX x NY cubes", "NX", "NY", 1, &sheet);
  add_one_size(*build, action, "ring", "a closed ring of N squares", "N", 3, &ring);
  add_two_sizes(*build, action, "tube", "a closed ring of N x NY cubes", "N", "NY", 3, &closed_ring_of_cubes);
  add_two_sizes(*build, action, "grid", "NX x NY squares", "NX", "NY", 1, &grid);
}

}  // namespace topocoll::cli
