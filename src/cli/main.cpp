// The topocoll command line: `topocoll demo`, `topocoll info FILE`,
// `topocoll build KIND ARGS --out FILE`.
#include <topocoll/topocoll.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace topocoll;

namespace {

const char* usage =
    "usage:\n"
    "  topocoll demo [--out DIR]            the flagship scene: the 20x2 sheet folds, the surgery closes it "
    "into a\n"
    "                                       tube, a token runs round it; then the same with the 2D ring; "
    "writes DIR (out/)\n"
    "  topocoll tube [fold options] [--check-every 10] [--settle 1000] [--laps 1] [--out run.h5 [--every "
    "100]]\n"
    "                                       the flagship scene for any sheet; prints its summary\n"
    "  topocoll fold [--nx 20] [--ny 2] [--dim 3] [--a 1] [--k 10] [--mu 2] [--m 1] [--dt 0.01] [--ramp 50]\n"
    "                [--epsilon 0.05] [--drag 0] [--integrator paper_euler] [--steps N | --max-steps "
    "1000000]\n"
    "                [--threads 0] [--out run.h5 [--every 100]]\n"
    "                                       fold until closed (or N steps); print the closure step and time\n"
    "  topocoll info FILE.h5                describe a saved topological collection\n"
    "  topocoll build sheet NX NY [--a A] --out FILE.h5\n"
    "  topocoll build ring N [--a A] --out FILE.h5\n"
    "  topocoll build tube N NY [--a A] --out FILE.h5\n"
    "  topocoll build grid NX NY [--a A] --out FILE.h5\n"
    "  topocoll --version\n";

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

Args parse(int argc, char** argv, int from) {
  Args a;
  for (int i = from; i < argc; ++i) {
    std::string s = argv[i];
    if (s.rfind("--", 0) == 0) {
      if (i + 1 >= argc) throw ValueError("option " + s + " needs a value");
      a.options[s.substr(2)] = argv[++i];
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

CellId integer(const std::string& text, const char* what) {
  CellId v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    throw ValueError(std::string(what) + " must be an integer, not '" + text + "'");
  return v;
}

double real(const std::string& text, const char* what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw ValueError(std::string(what) + " must be a number, not '" + text + "'");
}

void describe(const Complex& c, std::ostream& out) {
  out << "  dimension " << c.dimension() << ", counts";
  for (int d = 0; d <= c.dimension(); ++d) out << " " << c.count(d);
  out << "\n  betti";
  for (CellId b : c.betti()) out << " " << b;
  out << ", euler characteristic " << c.euler_characteristic() << "\n";
  if (c.dimension() >= 2) out << "  face-diagonal fibers " << face_diagonals(*c.view()).ends.size() << "\n";
  for (int d = 0; d <= c.dimension(); ++d) {
    if (c.fields(d).empty()) continue;
    out << "  fields of dimension " << d << ":";
    for (const auto& col : c.fields(d).columns()) out << " " << col->name() << ":" << col->type().name();
    out << "\n";
  }
}

struct FoldRun {
  std::int64_t closure_step = -1;
  double closure_time = 0;
  double seconds = 0;
  std::size_t frames = 0;
};

/// Folds, writing a frame every `every` steps to `out` (if not empty).
FoldRun run_fold(FoldScene& scene, std::int64_t max_steps, bool until_closed, const fs::path& out,
                 std::int64_t every) {
  std::unique_ptr<TimeSeriesWriter> series;
  if (!out.empty()) {
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    series = std::make_unique<TimeSeriesWriter>(out);
    series->write(scene.complex(), 0.0);
  }
  Mechanics::Run run;
  run.max_steps = max_steps;
  if (until_closed) run.stop = [&](const Mechanics&) { return scene.closed(); };
  run.every = every;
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

FoldOptions fold_options(const Args& a) {
  FoldOptions o;
  auto num = [&](const char* key, double& x) {
    if (a.options.count(key)) x = real(a.options.at(key), (std::string("--") + key).c_str());
  };
  auto whole = [&](const char* key, CellId& x) {
    if (a.options.count(key)) x = integer(a.options.at(key), (std::string("--") + key).c_str());
  };
  whole("nx", o.nx);
  whole("ny", o.ny);
  CellId dim = 3, threads = 0;
  whole("dim", dim);
  whole("threads", threads);
  o.dimension = static_cast<int>(dim);
  o.threads = static_cast<int>(threads);
  num("a", o.a);
  num("k", o.k);
  num("mu", o.mu);
  num("m", o.m);
  num("ramp", o.ramp_time);
  num("epsilon", o.epsilon);
  num("drag", o.drag);
  if (a.options.count("integrator")) o.integrator.integrator = parse_integrator(a.options.at("integrator"));
  double dt = 0.01;
  num("dt", dt);
  o.integrator.set_dt(dt);
  return o;
}

int fold(const Args& a) {
  for (const auto& [key, value] : a.options) {
    static const std::vector<std::string> known{
        "nx",      "ny",   "dim",        "a",     "k",         "mu",      "m",   "dt",   "ramp",
        "epsilon", "drag", "integrator", "steps", "max-steps", "threads", "out", "every"};
    if (std::find(known.begin(), known.end(), key) == known.end())
      throw ValueError("fold: unknown option --" + key);
  }
  FoldScene scene(fold_options(a));
  const bool fixed = a.options.count("steps") > 0;
  const std::int64_t steps =
      fixed ? integer(a.options.at("steps"), "--steps")
            : (a.options.count("max-steps") ? integer(a.options.at("max-steps"), "--max-steps") : 1000000);
  const std::int64_t every = a.options.count("every") ? integer(a.options.at("every"), "--every") : 100;
  if (steps < 0) throw ValueError("--steps must be >= 0");
  if (every < 1) throw ValueError("--every must be >= 1");
  const fs::path out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path();
  const FoldRun r = run_fold(scene, steps, !fixed, out, every);
  const FoldOptions& o = scene.options();
  std::cout << "fold " << o.nx << "x" << (o.dimension == 3 ? o.ny : 1) << " (" << o.dimension << "D), "
            << name(o.integrator.integrator) << " dt=" << o.integrator.dt() << ": "
            << scene.mechanics().steps() << " steps in " << r.seconds << " s\n";
  if (r.closure_step >= 0)
    std::cout << "closed at step " << r.closure_step << " (t = " << r.closure_time << "), gap " << scene.gap()
              << "\n";
  else
    std::cout << "not closed: gap " << scene.gap() << " at t = " << scene.mechanics().time() << "\n";
  if (!out.empty())
    std::cout << "trajectory: " << r.frames << " frames in " << fs::absolute(out).string() << "\n";
  return 0;
}

/// Runs the tube scene, writing a frame every `every` steps and at every phase
/// change (the frames after the surgery have the new topology) to `out` if given.
TubeSummary run_tube(TubeScene& scene, const fs::path& out, std::int64_t every, std::size_t* frames) {
  std::unique_ptr<TimeSeriesWriter> series;
  if (!out.empty()) {
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    series = std::make_unique<TimeSeriesWriter>(out);
    series->write(scene.complex(), 0.0);
  }
  TubeScene::Frame frame;
  if (series)
    frame = [&](const TubeScene& s, TubeScene::Phase) { series->write(s.complex(), s.mechanics().time()); };
  const TubeSummary summary = scene.run(frame, every);
  if (series) {
    if (frames) *frames = series->frames();
    series->close();
  }
  return summary;
}

TubeOptions tube_options(const Args& a) {
  TubeOptions o;
  o.fold = fold_options(a);
  if (a.options.count("check-every")) o.check_every = integer(a.options.at("check-every"), "--check-every");
  if (a.options.count("settle")) o.settle_steps = integer(a.options.at("settle"), "--settle");
  if (a.options.count("laps")) o.laps = integer(a.options.at("laps"), "--laps");
  if (a.options.count("max-steps")) o.max_fold_steps = integer(a.options.at("max-steps"), "--max-steps");
  return o;
}

int tube(const Args& a) {
  for (const auto& [key, value] : a.options) {
    static const std::vector<std::string> known{"nx",    "ny",          "dim",       "a",       "k",
                                                "mu",    "m",           "dt",        "ramp",    "epsilon",
                                                "drag",  "integrator",  "max-steps", "threads", "out",
                                                "every", "check-every", "settle",    "laps"};
    if (std::find(known.begin(), known.end(), key) == known.end())
      throw ValueError("tube: unknown option --" + key);
  }
  const TubeOptions o = tube_options(a);
  const std::int64_t every = a.options.count("every") ? integer(a.options.at("every"), "--every") : 100;
  if (every < 1) throw ValueError("--every must be >= 1");
  TubeScene scene(o);
  const fs::path out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path();
  std::size_t frames = 0;
  const TubeSummary s = run_tube(scene, out, every, &frames);
  std::cout << "tube " << o.fold.nx << "x" << (o.fold.dimension == 3 ? o.fold.ny : 1) << " ("
            << o.fold.dimension << "D), " << name(o.fold.integrator.integrator)
            << " dt=" << o.fold.integrator.dt() << "\n"
            << describe(s, o);
  if (!out.empty())
    std::cout << "trajectory: " << frames << " frames in " << fs::absolute(out).string() << "\n";
  return s.closure_step >= 0 && s.token_laps >= o.laps ? 0 : 1;
}

int demo(const Args& a) {
  const fs::path out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out");
  fs::create_directories(out);
  int status = 0;
  for (int dim : {3, 2}) {
    TubeOptions o;
    o.fold.dimension = dim;
    if (dim == 2) o.fold.nx = 12;
    TubeScene scene(o);
    const char* name_of = dim == 3 ? "tube" : "ring";
    std::cout << (dim == 3 ? "the flagship sheet, 20x2 cubes:\n" : "\nthe 2D row of 12 Odell squares:\n");
    describe(scene.complex(), std::cout);
    std::size_t frames = 0;
    const TubeSummary s = run_tube(scene, out / (std::string(name_of) + ".h5"), 100, &frames);
    std::cout << "folded with " << name(o.fold.integrator.integrator) << " (dt = " << o.fold.integrator.dt()
              << ", k = " << o.fold.k << ", mu = " << o.fold.mu << ", T_ramp = " << o.fold.ramp_time << ")\n"
              << describe(s, o);
    save(scene.complex(), out / (std::string(name_of) + "_final.h5"));
    std::cout << "wrote:\n"
              << "  " << fs::absolute(out / (std::string(name_of) + ".xdmf")).string() << "  (" << frames
              << " frames, the topology changes at the surgery; open in ParaView)\n"
              << "  " << fs::absolute(out / (std::string(name_of) + ".h5")).string() << "\n"
              << "  " << fs::absolute(out / (std::string(name_of) + "_final.h5")).string() << "  (the closed "
              << name_of << ")\n";
    if (s.closure_step < 0 || s.token_laps < o.laps || !s.valid_after) status = 1;
  }
  return status;
}

int build(const Args& a) {
  if (a.positional.empty() || !a.options.count("out")) throw ValueError("build needs a kind and --out FILE");
  const std::string kind = a.positional[0];
  const double size = a.options.count("a") ? real(a.options.at("a"), "--a") : 1.0;
  auto need = [&](std::size_t n) {
    if (a.positional.size() != n + 1)
      throw ValueError("build " + kind + " takes " + std::to_string(n) + " sizes");
  };
  Complex c = [&] {
    if (kind == "sheet") {
      need(2);
      return sheet(integer(a.positional[1], "NX"), integer(a.positional[2], "NY"), size);
    }
    if (kind == "tube") {
      need(2);
      return closed_ring_of_cubes(integer(a.positional[1], "N"), integer(a.positional[2], "NY"), size);
    }
    if (kind == "grid") {
      need(2);
      return grid(integer(a.positional[1], "NX"), integer(a.positional[2], "NY"), size);
    }
    if (kind == "ring") {
      need(1);
      return ring(integer(a.positional[1], "N"), size);
    }
    throw ValueError("unknown kind '" + kind + "' (sheet, tube, grid, ring)");
  }();
  save(c, a.options.at("out"));
  std::cout << "wrote " << a.options.at("out") << "\n";
  describe(c, std::cout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << usage;
    return 2;
  }
  const std::string command = argv[1];
  try {
    if (command == "--version") {
      std::cout << "topocoll " << TOPOCOLL_VERSION << "\n";
      return 0;
    }
    if (command == "--help" || command == "-h") {
      std::cout << usage;
      return 0;
    }
    const Args a = parse(argc, argv, 2);
    if (command == "demo") return demo(a);
    if (command == "tube") return tube(a);
    if (command == "fold") return fold(a);
    if (command == "build") return build(a);
    if (command == "info") {
      if (a.positional.size() != 1) throw ValueError("info takes one file");
      Complex c = load(a.positional[0]);
      std::cout << a.positional[0] << ":\n";
      describe(c, std::cout);
      return 0;
    }
    std::cerr << "topocoll: unknown command '" << command << "'\n" << usage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "topocoll " << command << ": " << e.what() << "\n";
    return 1;
  }
}
