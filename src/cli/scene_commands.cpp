// `topocoll demo`, `topocoll tube` and `topocoll fold`: the folding sheet, alone or
// as the tube scene (fold, surgery, token).
#include "cli/commands.hpp"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

namespace topocoll::cli {

namespace fs = std::filesystem;

namespace {

/// The options of the sheet and its mechanics, shared by fold and tube. The time
/// step and the integrator are kept apart because IntegratorOptions holds one
/// time step per integrator (set_dt sets them all).
struct SheetArgs {
  FoldOptions fold;
  double dt = FoldOptions{}.integrator.dt();
  std::string integrator{name(FoldOptions{}.integrator.integrator)};
  std::string precision{name(FoldOptions{}.precision)};

  FoldOptions options() const {
    FoldOptions o = fold;
    o.integrator.integrator = parse_integrator(integrator);
    o.integrator.set_dt(dt);
    o.precision = parse_precision(precision);
    return o;
  }
};

/// Where a run writes its trajectory (nowhere when `out` is empty).
struct TrajectoryArgs {
  std::string out;
  std::int64_t every = 100;
  double flush_seconds = TimeSeriesOptions{}.flush_seconds;
};

std::vector<std::string> integrator_names() {
  std::vector<std::string> names;
  for (Integrator i : all_integrators()) names.emplace_back(name(i));
  return names;
}

/// The check that a value is one of `names`, whose help lists them.
CLI::Validator one_of(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return CLI::IsMember(names).description("one of " + list);
}

void add_sheet_options(CLI::App& command, SheetArgs& a) {
  FoldOptions& o = a.fold;
  add_checked(command, "--nx", o.nx, "cells along the folding direction", at_least(3));
  add_checked(command, "--ny", o.ny, "cells along the tube axis, in 3D", at_least(1));
  add_checked(command, "--dim", o.dimension, "3: a sheet of cubes, 2: a row of Odell squares",
              CLI::IsMember({2, 3}).description(""));
  add_checked(command, "--a", o.a, "cell size", positive());
  add_checked(command, "--k", o.k, "stiffness of every spring", non_negative());
  add_checked(command, "--mu", o.mu, "damping of every spring", non_negative());
  add_checked(command, "--m", o.m, "mass of every vertex", positive());
  add_checked(command, "--dt", a.dt, "time step", positive());
  add_checked(command, "--ramp", o.ramp_time,
              "T_ramp, the time the rest lengths take to reach the folded ones", non_negative());
  add_checked(command, "--epsilon", o.epsilon, "closure threshold, in units of a", positive());
  add_checked(command, "--drag", o.drag, "global viscous drag", non_negative());
  add_checked(command, "--integrator", a.integrator, "time integrator", one_of(integrator_names()))
      ->type_name("NAME");
  add_checked(command, "--threads", o.threads, "threads of the mechanics (0: every core)", at_least(0));
  add_checked(command, "--precision", a.precision, "of the mechanics state (float32: explicit integrators)",
              one_of({"float64", "float32"}))
      ->type_name("NAME");
}

void add_trajectory_options(CLI::App& command, TrajectoryArgs& a) {
  command.add_option("--out", a.out, "write the trajectory to this HDF5 file (and its .xdmf)")
      ->type_name("FILE");
  add_checked(command, "--every", a.every, "write a frame every this many steps", at_least(1));
  add_checked(command, "--flush", a.flush_seconds,
              "publish the frames written so far every this many seconds (0: every frame); a killed run "
              "keeps them",
              non_negative())
      ->type_name("SECONDS");
}

std::unique_ptr<TimeSeriesWriter> open_trajectory(const TrajectoryArgs& a, const Complex& first) {
  const fs::path out = a.out;
  if (out.empty()) return nullptr;
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  TimeSeriesOptions options;
  options.flush_seconds = a.flush_seconds;
  auto series = std::make_unique<TimeSeriesWriter>(out, options);
  series->write(first, 0.0);
  return series;
}

/// "20x2 (3D), paper_euler dt=0.01"
std::string sheet_title(const FoldOptions& o) {
  std::ostringstream s;
  s << o.nx << "x" << (o.dimension == 3 ? o.ny : 1) << " (" << o.dimension << "D), "
    << name(o.integrator.integrator) << " dt=" << o.integrator.dt();
  return s.str();
}

void print_trajectory(const fs::path& out, std::size_t frames) {
  if (!out.empty())
    std::cout << "trajectory: " << frames << " frames in " << fs::absolute(out).string() << "\n";
}

// --- fold ---

struct FoldArgs {
  SheetArgs sheet;
  std::int64_t steps = -1;  ///< a fixed number of steps; < 0: until closed
  std::int64_t max_steps = 1000000;
  TrajectoryArgs trajectory;
};

struct FoldRun {
  std::int64_t closure_step = -1;
  double closure_time = 0;
  double seconds = 0;
  std::size_t frames = 0;
};

/// Folds, writing a frame every `trajectory.every` steps to its file (if any).
FoldRun run_fold(FoldScene& scene, std::int64_t max_steps, bool until_closed,
                 const TrajectoryArgs& trajectory) {
  std::unique_ptr<TimeSeriesWriter> series = open_trajectory(trajectory, scene.complex());
  Mechanics::Run run;
  run.max_steps = max_steps;
  if (until_closed) run.stop = [&](const Mechanics&) { return scene.closed(); };
  run.every = trajectory.every;
  if (series) run.progress = [&](const Mechanics& m) { series->write(scene.complex(), m.time()); };
  const auto t0 = std::chrono::steady_clock::now();
  scene.mechanics().run(run);
  FoldRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (scene.closed()) {
    r.closure_step = scene.mechanics().steps();
    r.closure_time = scene.mechanics().time();
  }
  if (series) {
    r.frames = series->frames();
    series->close();
  }
  return r;
}

int fold(const FoldArgs& a) {
  FoldScene scene(a.sheet.options());
  const bool fixed = a.steps >= 0;
  const fs::path out = a.trajectory.out;
  const FoldRun r = run_fold(scene, fixed ? a.steps : a.max_steps, !fixed, a.trajectory);
  std::cout << "fold " << sheet_title(scene.options()) << ": " << scene.mechanics().steps() << " steps in "
            << r.seconds << " s\n";
  if (r.closure_step >= 0)
    std::cout << "closed at step " << r.closure_step << " (t = " << r.closure_time << "), gap " << scene.gap()
              << "\n";
  else
    std::cout << "not closed: gap " << scene.gap() << " at t = " << scene.mechanics().time() << "\n";
  print_trajectory(out, r.frames);
  return success;
}

// --- tube and demo ---

struct TubeArgs {
  SheetArgs sheet;
  TubeOptions tube;  ///< its `fold` is taken from `sheet`
  TrajectoryArgs trajectory;

  TubeOptions options() const {
    TubeOptions o = tube;
    o.fold = sheet.options();
    return o;
  }
};

/// Runs the tube scene, writing a frame every `trajectory.every` steps and at every
/// phase change (the frames after the surgery have the new topology) to its file if any.
TubeSummary run_tube(TubeScene& scene, const TrajectoryArgs& trajectory, std::size_t* frames) {
  std::unique_ptr<TimeSeriesWriter> series = open_trajectory(trajectory, scene.complex());
  TubeSummary summary;
  {
    ProgressLine bar;
    const TubeScene::Frame frame = [&](const TubeScene& s, TubeScene::Phase phase) {
      if (series) series->write(s.complex(), s.mechanics().time());
      std::ostringstream what;
      what << std::setprecision(3) << name(phase);
      if (phase == TubeScene::Phase::folding) what << ": gap " << s.gap() << " a";
      bar.show(what.str(), s.mechanics().steps());
    };
    summary = scene.run(frame, trajectory.every);
  }
  if (series) {
    if (frames) *frames = series->frames();
    series->close();
  }
  return summary;
}

int tube(const TubeArgs& a) {
  const TubeOptions o = a.options();
  TubeScene scene(o);
  const fs::path out = a.trajectory.out;
  std::size_t frames = 0;
  const TubeSummary s = run_tube(scene, a.trajectory, &frames);
  std::cout << "tube " << sheet_title(o.fold) << "\n" << topocoll::describe(s, o);
  print_trajectory(out, frames);
  if (!s.tube) std::cerr << "topocoll tube: error: not a tube: " << s.problem << "\n";
  return s.tube && s.token_laps >= o.laps ? success : failure;
}

/// One scene of the demo, written to `out`/NAME.h5, NAME.xdmf and NAME_final.h5;
/// returns whether it closed, the token finished its laps and the result is valid.
bool demo_scene(const fs::path& out, int dim) {
  TubeOptions o;
  o.fold.dimension = dim;
  if (dim == 2) o.fold.nx = 12;
  TubeScene scene(o);
  const std::string name_of = dim == 3 ? "tube" : "ring";
  std::cout << (dim == 3 ? "the flagship sheet, 20x2 cubes:\n" : "\nthe 2D row of 12 Odell squares:\n");
  cli::describe(scene.complex(), std::cout);
  std::size_t frames = 0;
  TrajectoryArgs trajectory;
  trajectory.out = (out / (name_of + ".h5")).string();
  const TubeSummary s = run_tube(scene, trajectory, &frames);
  std::cout << "folded with " << name(o.fold.integrator.integrator) << " (dt = " << o.fold.integrator.dt()
            << ", k = " << o.fold.k << ", mu = " << o.fold.mu << ", T_ramp = " << o.fold.ramp_time << ")\n"
            << topocoll::describe(s, o);
  save(scene.complex(), out / (name_of + "_final.h5"));
  std::cout << "wrote:\n"
            << "  " << fs::absolute(out / (name_of + ".xdmf")).string() << "  (" << frames
            << " frames, the topology changes at the surgery; open in ParaView)\n"
            << "  " << fs::absolute(out / (name_of + ".h5")).string() << "\n"
            << "  " << fs::absolute(out / (name_of + "_final.h5")).string() << "  (the closed " << name_of
            << ")\n";
  return s.tube && s.token_laps >= o.laps;
}

int demo(const fs::path& out) {
  fs::create_directories(out);
  int status = success;
  for (int dim : {3, 2})
    if (!demo_scene(out, dim)) status = failure;
  return status;
}

}  // namespace

void add_fold(CLI::App& app, Action& action) {
  auto a = std::make_shared<FoldArgs>();
  CLI::App* command = add_command(
      app, "fold", "Fold a sheet until it closes (or for N steps); print the closure step and time");
  add_sheet_options(*command, a->sheet);
  CLI::Option* steps =
      add_checked(*command, "--steps", a->steps, "take exactly N steps", at_least(0))->default_str("");
  add_checked(*command, "--max-steps", a->max_steps, "give up closing after this many steps", at_least(0))
      ->excludes(steps);
  add_trajectory_options(*command, a->trajectory);
  command->callback([a, &action] { action = [a] { return fold(*a); }; });
}

void add_tube(CLI::App& app, Action& action) {
  auto a = std::make_shared<TubeArgs>();
  TubeOptions& o = a->tube;
  CLI::App* command =
      add_command(app, "tube",
                  "The flagship scene for any sheet: it folds, the surgery closes it, a token "
                  "runs round it; print its summary");
  add_sheet_options(*command, a->sheet);
  add_checked(*command, "--max-steps", o.max_fold_steps, "give up folding after this many steps",
              at_least(0));
  add_checked(*command, "--check-every", o.check_every, "try the surgery every this many steps", at_least(1));
  add_checked(*command, "--settle", o.settle_steps,
              "mechanics steps on the closed tube before the token starts", at_least(0));
  add_checked(*command, "--laps", o.laps, "laps of the token round the tube", at_least(0));
  add_trajectory_options(*command, a->trajectory);
  command->footer(
      "Exit status: 0 success; 1 wrong arguments, a failed run, or the sheet did not close or the token did "
      "not finish its laps.");
  command->callback([a, &action] { action = [a] { return tube(*a); }; });
}

void add_demo(CLI::App& app, Action& action) {
  auto out = std::make_shared<std::string>("out");
  CLI::App* command =
      add_command(app, "demo",
                  "The flagship scene: the 20x2 sheet folds, the surgery closes it into a tube, a "
                  "token runs round it; then the same with the 2D ring");
  command->add_option("--out", *out, "the directory written (tube.xdmf, tube.h5, tube_final.h5, ring.*)")
      ->type_name("DIR")
      ->capture_default_str();
  command->footer(
      "Exit status: 0 success; 1 wrong arguments, a failed run, or a scene did not close, its token did not "
      "finish its laps or its result is not a valid complex.");
  command->callback([out, &action] { action = [out] { return demo(*out); }; });
}

}  // namespace topocoll::cli
