// implicit_euler's matrix-free operator: one application (one conjugate-gradient
// iteration) recomputing every spring's geometry, beside one reading the blocks
// prepared once per step, on the fold's sheets; the same products, bit for bit.
//
//   bench_implicit [--sizes 100,316] [--threads 1] [--repeats 7]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dynamics/forces.hpp"
#include "measure.hpp"
#include "topocoll/scene/fold_scene.hpp"

using namespace topocoll;

int main(int argc, char** argv) {
  std::vector<int> sizes = {100, 316};
  int threads = 1, repeats = 7;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes")) {
      sizes.clear();
      for (char* t = std::strtok(argv[++i], ","); t; t = std::strtok(nullptr, ","))
        sizes.push_back(std::atoi(t));
    } else if (!std::strcmp(argv[i], "--threads")) {
      threads = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--repeats")) {
      repeats = std::atoi(argv[++i]);
    }
  }
  std::printf(
      "implicit_euler operator on the n x n fold sheet at t = 10 (dt = 0.01), %d thread(s); medians of "
      "%d\n\n",
      threads, repeats);
  std::printf("%9s %10s %14s %14s %12s %9s %12s %6s\n", "sheet", "springs", "apply (geom)", "apply (cache)",
              "prepare", "speed-up", "break-even", "same");
  for (int n : sizes) {
    FoldOptions o;
    o.nx = n;
    o.ny = n;
    o.integrator.integrator = Integrator::symplectic_euler;
    o.threads = threads;
    FoldScene scene(o);
    Mechanics::Run run;
    run.max_steps = 1000;  // leave the flat start: springs stretched and compressed
    scene.mechanics().run(run);
    Complex& c = scene.complex();
    const SpringNetwork& net = scene.mechanics().network();
    detail::StateRef s;
    s.dim = 3;
    s.n = static_cast<std::size_t>(c.count(0));
    const char* pn[3] = {"px", "py", "pz"};
    const char* vn[3] = {"vx", "vy", "vz"};
    for (std::size_t k = 0; k < 3; ++k) {
      s.p[k] = c.field(0, pn[k]).values<const double>().data();
      s.v[k] = c.field(0, vn[k]).values<const double>().data();
    }
    detail::ImplicitOperator recompute{
        &net, &scene.mechanics().options().springs, s, detail::MassRef{}, 0.01, 10.0, true, threads};
    detail::ImplicitGeometry geometry;
    detail::ImplicitOperator cached = recompute;
    cached.geometry = &geometry;
    std::vector<double> x(3 * s.n), y0(3 * s.n), y1(3 * s.n);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = 1e-3 * static_cast<double>((i * 7919) % 101);
    std::vector<double> t_geom, t_cache, t_prep;
    for (int r = 0; r < repeats; ++r) {
      t_geom.push_back(bench::seconds_of([&] { recompute.apply(x.data(), y0.data()); }));
      t_prep.push_back(bench::seconds_of([&] { cached.prepare(); }));
      t_cache.push_back(bench::seconds_of([&] { cached.apply(x.data(), y1.data()); }));
    }
    const double g = bench::median(t_geom), ca = bench::median(t_cache), p = bench::median(t_prep);
    std::printf("%9s %10lld %12.2f ms %12.2f ms %9.2f ms %8.2fx %9.1f it %6s\n",
                (std::to_string(n) + "x" + std::to_string(n)).c_str(), static_cast<long long>(net.springs()),
                g * 1e3, ca * 1e3, p * 1e3, g / ca, p / (g - ca), y0 == y1 ? "yes" : "NO");
  }
  std::printf(
      "\nbreak-even: the CG iterations per step from which preparing pays (prepare / saving per apply).\n");
  return 0;
}
