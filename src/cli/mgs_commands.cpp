// `topocoll check`, `topocoll run` and `topocoll repl`: MGS programs as text.
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/lang/run.hpp"

namespace topocoll::cli {

namespace {

std::atomic<bool> interrupted{false};

extern "C" void on_interrupt(int) {
  interrupted = true;
}

/// Ctrl-C stops a run at the next progress report instead of killing the process,
/// so that what the run wrote so far stays readable.
struct InterruptGuard {
  using Handler = void (*)(int);
  Handler previous;
  InterruptGuard() : previous(std::signal(SIGINT, on_interrupt)) { interrupted = false; }
  ~InterruptGuard() { std::signal(SIGINT, previous); }
};

struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("interrupted (Ctrl-C)") {}
};

struct RunArgs {
  std::string file, out;
  int threads = 0;
  std::int64_t seed = 0;
};

lang::RunOptions run_options(const RunArgs& a, std::shared_ptr<ProgressLine> line) {
  lang::RunOptions o;
  o.threads = a.threads;
  o.seed = static_cast<std::uint64_t>(a.seed);
  o.progress = [line](const std::string& what, std::int64_t done, std::int64_t total) {
    if (interrupted) throw Stopped();
    line->show(total < 0 ? what + " (to a fixpoint)" : what + " (" + std::to_string(total) + " steps)", done);
  };
  return o;
}

/// With `on` (an MGS expression such as "sheet(20, 2)"), also compiles every
/// transformation and patch, in order, against that collection and prints its plan
/// (a rule that reads fields the collection lacks says so instead).
int check(const std::string& file, const std::string& on) {
  const lang::Program program = lang::load(file);
  std::cout << program.describe();
  if (on.empty()) return success;
  const lang::Program with = lang::compile(program.source().text() + "\n__on := " + on + ";;\n", file);
  lang::RunOptions o;
  o.declarations_only = true;
  lang::Runner runner(with, o);
  runner.run();
  runner.run_from(with, with.phrases() - 1);
  Complex& c = runner.collection("__on");
  with.declare_record_types(c);
  std::cout << "\nplans on " << on << ":\n";
  for (const auto& t : with.transformations()) {
    try {
      std::cout << rewrite::CompiledTransformation(t, c).explain();
    } catch (const std::exception& e) {
      std::cout << "transformation '" << t.name << "': not compiled on this collection: " << e.what() << "\n";
    }
  }
  for (const auto& p : with.patches()) {
    try {
      std::cout << rewrite::CompiledPatch(p, c).explain(c);
    } catch (const std::exception& e) {
      std::cout << "patch '" << p.name << "': not compiled on this collection: " << e.what() << "\n";
    }
  }
  return success;
}

int run(const RunArgs& a) {
  const lang::Program program = lang::load(a.file);
  InterruptGuard guard;
  lang::Runner runner(program, run_options(a, std::make_shared<ProgressLine>()));
  try {
    runner.run();
  } catch (const Stopped&) {
    std::cerr << "topocoll run: interrupted (Ctrl-C)\n";
    return failure;
  }
  const auto names = runner.collections();
  if (!a.out.empty()) {
    if (names.empty()) throw ValueError("--out: the program bound no collection to save");
    save(runner.collection(names.back()), a.out);
    std::cout << "wrote " << a.out << " (the collection '" << names.back() << "')\n";
  }
  return success;
}

/// Reads phrases ending in ";;" and runs each as it is complete; an error shows and
/// the toplevel goes on with the phrases before it.
int repl(const RunArgs& a) {
  std::string accepted, pending, line;
  std::unique_ptr<lang::Program> program;
  std::unique_ptr<lang::Runner> runner;
  std::size_t phrases = 0;
  InterruptGuard guard;
  std::cout << "topocoll " << TOPOCOLL_VERSION << " MGS toplevel; end each phrase with ;; (Ctrl-D quits)\n# "
            << std::flush;
  while (std::getline(std::cin, line)) {
    pending += line + "\n";
    if (line.find(";;") == std::string::npos) {
      std::cout << "  " << std::flush;
      continue;
    }
    try {
      auto next = std::make_unique<lang::Program>(lang::compile(accepted + pending, "<toplevel>"));
      lang::RunOptions o = run_options(a, std::make_shared<ProgressLine>());
      o.echo_results = true;
      if (!runner) runner = std::make_unique<lang::Runner>(*next, o);
      runner->run_from(*next, phrases);
      phrases = next->phrases();
      program = std::move(next);
      accepted += pending;
    } catch (const std::exception& e) {
      std::cout << e.what() << "\n";
    }
    pending.clear();
    interrupted = false;
    std::cout << "# " << std::flush;
  }
  std::cout << "\n";
  return success;
}

}  // namespace

void add_mgs(CLI::App& app, Action& action) {
  auto file = std::make_shared<std::string>();
  auto on = std::make_shared<std::string>();
  CLI::App* c = add_command(app, "check", "Parse, check and lower an MGS program; print what it declares");
  c->add_option("FILE", *file, "an MGS program (.mgs)")->required()->check(CLI::ExistingFile);
  c->add_option("--on", *on,
                "an MGS expression (\"sheet(20, 2)\"): print every plan compiled on that collection")
      ->type_name("EXPR");
  c->callback([file, on, &action] { action = [file, on] { return check(*file, *on); }; });

  auto a = std::make_shared<RunArgs>();
  CLI::App* r = add_command(app, "run", "Run an MGS program (Ctrl-C stops it)");
  r->add_option("FILE", a->file, "an MGS program (.mgs)")->required()->check(CLI::ExistingFile);
  r->add_option("--out", a->out, "save the last collection the program bound (HDF5)")->type_name("FILE");
  add_checked(*r, "--threads", a->threads, "engine threads, 0: every core", at_least(0));
  add_checked(*r, "--seed", a->seed, "seed of the applications that give none", at_least(0));
  r->callback([a, &action] { action = [a] { return run(*a); }; });

  auto t = std::make_shared<RunArgs>();
  CLI::App* l = add_command(app, "repl", "The MGS toplevel: phrases ending in ;; run as they are typed");
  add_checked(*l, "--threads", t->threads, "engine threads, 0: every core", at_least(0));
  l->callback([t, &action] { action = [t] { return repl(*t); }; });
}

}  // namespace topocoll::cli
