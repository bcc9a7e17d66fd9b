// The topocoll command line: `topocoll SUBCOMMAND [OPTIONS]`; `topocoll --help` lists
// the subcommands, `topocoll SUBCOMMAND --help` their options.
#include "cli/commands.hpp"

#include <iostream>

using namespace topocoll::cli;

namespace {

const char* footer =
    "Run 'topocoll SUBCOMMAND --help' for a subcommand's options.\n\n"
    "Exit status:\n"
    "  0  success\n"
    "  1  a subcommand's arguments were wrong, or it failed (tube, demo: the sheet did not close\n"
    "     or the token did not finish its laps)\n"
    "  2  no subcommand, or an unknown one";

/// `app` and the subcommands the line selected, outermost first.
std::vector<const CLI::App*> selected(const CLI::App& app) {
  std::vector<const CLI::App*> chain{&app};
  while (!chain.back()->get_subcommands().empty()) chain.push_back(chain.back()->get_subcommands().front());
  return chain;
}

/// "topocoll build sheet"
std::string command_path(const CLI::App& app) {
  std::string path;
  for (const CLI::App* c : selected(app)) path += (path.empty() ? "" : " ") + c->get_name();
  return path;
}

int usage_error(const CLI::App& app, const std::string& message) {
  const std::string path = command_path(app);
  std::cerr << path << ": " << message << "\n(run '" << path << " --help' for its usage)\n";
  const bool selected_a_subcommand = selected(app).size() > 1;
  return selected_a_subcommand ? failure : no_command;
}

/// The first argument no subcommand took, as a message; empty when there is none.
std::string unexpected_argument(const CLI::App& app) {
  const std::vector<std::string> extra = app.remaining(true);
  if (extra.empty()) return "";
  const std::string& first = extra.front();
  if (first.rfind("-", 0) == 0) return "unknown option " + first;
  const CLI::App& innermost = *selected(app).back();
  const bool takes_subcommands = !innermost.get_subcommands([](const CLI::App*) { return true; }).empty();
  if (takes_subcommands) return "unknown subcommand '" + first + "'";
  return "unexpected argument '" + first + "'";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("topocoll: topological collections, their dynamical structure and the folding sheet",
               "topocoll");
  app.set_version_flag("--version", std::string("topocoll ") + TOPOCOLL_VERSION);
  app.require_subcommand(0, 1);
  app.allow_extras();
  app.footer(footer);
  Action action;
  for (auto add : {add_demo, add_tube, add_fold, add_grow, add_sweep, add_info, add_build, add_mgs,
                   add_render, add_movie})
    add(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // An unknown option or argument is the likelier cause of a later error (a
    // missing subcommand or argument): name it.
    const std::string message = unexpected_argument(app);
    return usage_error(app, message.empty() ? e.what() : message);
  }
  if (const std::string message = unexpected_argument(app); !message.empty())
    return usage_error(app, message);
  if (!action) {
    std::cerr << app.help();
    return no_command;
  }
  try {
    return action();
  } catch (const std::exception& e) {
    std::cerr << command_path(app) << ": " << e.what() << "\n";
    return failure;
  }
}
