// Speed against error for the 20x2 fold up to t = 60 (before it closes): every
// integrator over a sweep of dt from the largest stable one down by factors of 2
// (dopri5: a sweep of rtol), against a reference run (rk4, dt = 1e-4) made in the
// same run. Prints the table and writes it as CSV for bench/plot_work_precision.py.
//
// Each sweep has at least --levels points and goes on (up to 14) until the error is
// below 5e-5, so that every curve crosses the error 1e-4 of the comparison.
//
//   bench_work_precision [--csv work_precision.csv] [--levels 6] [--repeats 3]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/scene/fold_scene.hpp"

using namespace topocoll;

namespace {

constexpr double horizon = 60.0;

struct Result {
  bool stable = false;
  double seconds = 0;  // median wall time of the run
  std::vector<double> positions;
  double energy = 0;
  std::int64_t steps = 0;
};

Result run(Integrator integrator, double dt, double rtol, int repeats,
           Precision precision = Precision::float64) {
  Result r;
  std::vector<double> times;
  for (int rep = 0; rep < repeats; ++rep) {
    FoldOptions o;
    o.integrator.integrator = integrator;
    o.integrator.set_dt(dt);
    o.integrator.adaptive.rtol = rtol;
    o.integrator.adaptive.atol = rtol * 1e-3;
    o.threads = 1;
    o.precision = precision;
    FoldScene scene(o);
    Mechanics::Run plan;
    if (integrator == Integrator::dopri5) {
      plan.until_time = horizon;
    } else {
      plan.max_steps = static_cast<std::int64_t>(std::llround(horizon / dt));
    }
    try {
      times.push_back(bench::seconds_of([&] { scene.mechanics().run(plan); }));
    } catch (const NumericalError&) {
      return r;  // unstable at this dt
    }
    if (rep == 0) {
      for (const char* name : {"px", "py", "pz"}) {
        auto p = scene.complex().field(0, name).values<double>();
        r.positions.insert(r.positions.end(), p.begin(), p.end());
      }
      r.energy = scene.mechanics().diagnostics().energy();
      r.steps = scene.mechanics().steps();
      if (std::abs(scene.mechanics().time() - horizon) > 1e-9) return r;
    }
  }
  r.stable = true;
  r.seconds = bench::median(times);
  return r;
}

double max_distance(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size() / 3;
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::hypot(a[i] - b[i], a[n + i] - b[n + i], a[2 * n + i] - b[2 * n + i]));
  return worst;
}

/// Time at which a log-log interpolation of (error, time) reaches `target` error.
double time_at(const std::vector<std::pair<double, double>>& pts, double target) {
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const auto [e0, t0] = pts[i];
    const auto [e1, t1] = pts[i + 1];
    if ((e0 - target) * (e1 - target) <= 0 && e0 != e1) {
      const double w = (std::log(target) - std::log(e0)) / (std::log(e1) - std::log(e0));
      return std::exp(std::log(t0) + w * (std::log(t1) - std::log(t0)));
    }
  }
  return std::nan("");
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv = "work_precision.csv";
  int levels = 6, repeats = 3;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv"))
      csv = argv[++i];
    else if (!std::strcmp(argv[i], "--levels"))
      levels = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeats"))
      repeats = std::atoi(argv[++i]);
  }
  std::printf(
      "Work against precision: the 20x2 fold (k = 10, mu = 2, m = 1, T_ramp = 50) to t = %.0f, one thread.\n",
      horizon);
  std::printf(
      "Reference: rk4 with dt = 1e-4. Error: the largest vertex distance to the reference at t = 60;\n");
  std::printf("energy error: |E - E_ref| / E_ref. Times are medians of %d runs.\n\n", repeats);
  const Result reference = run(Integrator::rk4, 1e-4, 0, 1);
  std::ofstream out(csv);
  out << "integrator,precision,dt,rtol,steps,seconds,seconds_per_time_unit,error,energy_error\n";
  std::printf("%-25s %10s %9s %9s %12s %11s %11s\n", "integrator", "dt|rtol", "steps", "time s",
              "s/time unit", "error", "energy err");
  std::vector<std::pair<std::string, std::vector<std::pair<double, double>>>> curves;
  // dt values divide both the end of the ramp (50) and the horizon (60) exactly.
  const double largest[] = {0.4, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125};
  std::vector<std::pair<Integrator, Precision>> lines;
  for (Integrator integrator : all_integrators()) lines.emplace_back(integrator, Precision::float64);
  // float32 serves the explicit schemes only.
  for (Integrator integrator : all_integrators())
    if (integrator != Integrator::implicit_euler && integrator != Integrator::dopri5)
      lines.emplace_back(integrator, Precision::float32);
  for (const auto& [integrator, precision] : lines) {
    std::vector<std::pair<double, double>> curve;
    const bool adaptive = integrator == Integrator::dopri5;
    const std::string label =
        std::string(name(integrator)) + (precision == Precision::float32 ? " float32" : "");
    double dt0 = 0;
    if (!adaptive) {
      for (double dt : largest) {
        const Result r = run(integrator, dt, 0, 1, precision);
        if (r.stable && max_distance(r.positions, reference.positions) < 1.0) {
          dt0 = dt;
          break;
        }
      }
      if (dt0 == 0) {
        std::printf("%-25s no stable dt >= %g\n", label.c_str(), largest[7]);
        continue;
      }
    }
    double last_error = 1e300;
    for (int level = 0; level < 14 && (level < levels || last_error > 5e-5); ++level) {
      const double dt = adaptive ? 0.01 : dt0 / std::pow(2.0, level);
      const double rtol = adaptive ? std::pow(10.0, -3 - level) : 0;
      // Fewer repeats for the long runs: their own length averages the noise.
      const Result r = run(integrator, dt, rtol, horizon / dt > 1e5 ? 1 : repeats, precision);
      if (!r.stable) continue;
      const double error = max_distance(r.positions, reference.positions);
      const double energy_error = std::abs(r.energy - reference.energy) / std::abs(reference.energy);
      std::printf("%-25s %10.3g %9lld %9.4f %12.3e %11.3e %11.3e\n", label.c_str(), adaptive ? rtol : dt,
                  static_cast<long long>(r.steps), r.seconds, r.seconds / horizon, error, energy_error);
      out << name(integrator) << "," << name(precision) << "," << (adaptive ? 0.0 : dt) << "," << rtol << ","
          << r.steps << "," << r.seconds << "," << r.seconds / horizon << "," << error << "," << energy_error
          << "\n";
      std::fflush(stdout);
      curve.emplace_back(error, r.seconds / horizon);
      // float32 reaches a floor where rounding outweighs the truncation error: smaller
      // steps only add rounding, so the curve ends there.
      if (precision == Precision::float32 && error > 0.8 * last_error) break;
      last_error = error;
    }
    curves.emplace_back(label, curve);
  }
  std::printf(
      "\nAt equal error 1e-4, wall time per simulated time unit (log-log interpolation; a curve\n"
      "already below 1e-4 at its largest stable dt counts its cheapest run, an upper bound):\n");
  double paper = std::nan(""), best = std::numeric_limits<double>::infinity();
  std::string best_name;
  for (const auto& [n, c] : curves) {
    double t = time_at(c, 1e-4);
    const bool bound = std::isnan(t) && !c.empty() && c.front().first < 1e-4;
    if (bound) t = c.front().second;
    std::printf("  %-25s %s\n", n.c_str(),
                std::isnan(t) ? "(does not reach 1e-4 in the sweep)"
                              : ((bound ? "<= " : "   ") + std::to_string(t) + " s").c_str());
    if (n == "paper_euler") paper = t;
    if (!std::isnan(t) && t < best) {
      best = t;
      best_name = n;
    }
  }
  std::printf(
      "best: %s, %.0fx faster than paper_euler at error 1e-4 (goal: >= 10x) -> %s\n", best_name.c_str(),
      paper / best,
      std::isnan(paper) ? "paper_euler did not reach 1e-4" : (paper / best >= 10 ? "met" : "NOT met"));
  std::printf("CSV: %s (plot: bench/plot_work_precision.py)\n", csv.c_str());
  return 0;
}
