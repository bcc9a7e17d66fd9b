// The mechanics step per spring on 2D grids of squares (sides and diagonals as
// springs), beside two versions of the same step written here for this one shape:
//   - a hand-written structured-grid stencil: the lattice's neighbours by index
//     arithmetic, each spring once, its force added to both ends, then the update;
//   - an Eigen version of the generic step: the springs as index arrays, Eigen
//     array expressions over gathered SoA columns (indexed views), the force sums
//     by a scatter loop (Eigen has no scatter-add).
// All three compute the same physics (symplectic Euler, k = 1, mu = 0.1, rest
// lengths 1 and sqrt 2); the positions after the timed steps are compared.
//
//   bench_stencil [--sizes 127,1023] [--repeats 7] [--threads 1]
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"

using namespace topocoll;

namespace {

constexpr double k = 1.0, mu = 0.1, dt = 0.01, side = 1.0;
const double diagonal = std::sqrt(2.0);

/// The starting heights of the lattice: a small deterministic ripple, so springs work.
double ripple_x(std::size_t i, std::size_t j) {
  return 0.02 * std::sin(0.7 * static_cast<double>(i) + 0.3 * static_cast<double>(j));
}
double ripple_y(std::size_t i, std::size_t j) {
  return 0.02 * std::cos(0.4 * static_cast<double>(i) - 0.9 * static_cast<double>(j));
}

/// The lattice state of an (n+1) x (n+1) grid, vertex (i, j) at i + (n+1) j.
struct Lattice {
  std::size_t side_count;  // n + 1
  std::vector<double> px, py, vx, vy, fx, fy;
  explicit Lattice(std::size_t n) : side_count(n + 1) {
    const std::size_t m = side_count * side_count;
    px.resize(m);
    py.resize(m);
    vx.assign(m, 0);
    vy.assign(m, 0);
    fx.assign(m, 0);
    fy.assign(m, 0);
    for (std::size_t j = 0; j < side_count; ++j)
      for (std::size_t i = 0; i < side_count; ++i) {
        px[i + side_count * j] = static_cast<double>(i) + ripple_x(i, j);
        py[i + side_count * j] = static_cast<double>(j) + ripple_y(i, j);
      }
  }
};

/// One spring (a, b): its force added to b, subtracted from a.
inline void spring(Lattice& s, std::size_t a, std::size_t b, double rest) {
  const double dx = s.px[b] - s.px[a], dy = s.py[b] - s.py[a];
  const double L = std::sqrt(dx * dx + dy * dy), inv = 1.0 / L;
  const double ex = dx * inv, ey = dy * inv;
  const double rate = (s.vx[b] - s.vx[a]) * ex + (s.vy[b] - s.vy[a]) * ey;
  const double f = k * (rest - L) - mu * rate;
  s.fx[a] -= f * ex;
  s.fy[a] -= f * ey;
  s.fx[b] += f * ex;
  s.fy[b] += f * ey;
}

void stencil_step(Lattice& s) {
  const std::size_t w = s.side_count, m = w * w;
  std::fill(s.fx.begin(), s.fx.end(), 0.0);
  std::fill(s.fy.begin(), s.fy.end(), 0.0);
  for (std::size_t j = 0; j < w; ++j)
    for (std::size_t i = 0; i < w; ++i) {
      const std::size_t v = i + w * j;
      if (i + 1 < w) spring(s, v, v + 1, side);
      if (j + 1 < w) {
        spring(s, v, v + w, side);
        if (i + 1 < w) spring(s, v, v + w + 1, diagonal);
        if (i > 0) spring(s, v, v + w - 1, diagonal);
      }
    }
  for (std::size_t v = 0; v < m; ++v) {
    s.vx[v] += dt * s.fx[v];
    s.vy[v] += dt * s.fy[v];
    s.px[v] += dt * s.vx[v];
    s.py[v] += dt * s.vy[v];
  }
}

/// The generic step in Eigen: springs as index arrays, array expressions per spring.
struct EigenStep {
  Eigen::ArrayXi a, b;
  Eigen::ArrayXd rest;
  explicit EigenStep(const Lattice& s) {
    std::vector<int> as, bs;
    std::vector<double> rs;
    const std::size_t w = s.side_count;
    auto add = [&](std::size_t x, std::size_t y, double r) {
      as.push_back(static_cast<int>(x));
      bs.push_back(static_cast<int>(y));
      rs.push_back(r);
    };
    for (std::size_t j = 0; j < w; ++j)
      for (std::size_t i = 0; i < w; ++i) {
        const std::size_t v = i + w * j;
        if (i + 1 < w) add(v, v + 1, side);
        if (j + 1 < w) {
          add(v, v + w, side);
          if (i + 1 < w) add(v, v + w + 1, diagonal);
          if (i > 0) add(v, v + w - 1, diagonal);
        }
      }
    a = Eigen::Map<Eigen::ArrayXi>(as.data(), static_cast<Eigen::Index>(as.size()));
    b = Eigen::Map<Eigen::ArrayXi>(bs.data(), static_cast<Eigen::Index>(bs.size()));
    rest = Eigen::Map<Eigen::ArrayXd>(rs.data(), static_cast<Eigen::Index>(rs.size()));
  }
  // Per-spring temporaries, allocated once: the step itself allocates nothing.
  mutable Eigen::ArrayXd dx, dy, L, ex, ey, gx, gy;
  void step(Lattice& s) const {
    using Map = Eigen::Map<Eigen::ArrayXd>;
    const auto m = static_cast<Eigen::Index>(s.px.size());
    Map px(s.px.data(), m), py(s.py.data(), m), vx(s.vx.data(), m), vy(s.vy.data(), m);
    Map fx(s.fx.data(), m), fy(s.fy.data(), m);
    dx = px(b) - px(a);
    dy = py(b) - py(a);
    L = (dx * dx + dy * dy).sqrt();
    ex = dx / L;
    ey = dy / L;
    // gx first holds the force magnitude f = k (L0 - L) - mu dL/dt.
    gx = k * (rest - L) - mu * ((vx(b) - vx(a)) * ex + (vy(b) - vy(a)) * ey);
    gy = gx * ey;
    gx *= ex;
    fx.setZero();
    fy.setZero();
    for (Eigen::Index t = 0; t < a.size(); ++t) {
      fx[a[t]] -= gx[t];
      fy[a[t]] -= gy[t];
      fx[b[t]] += gx[t];
      fy[b[t]] += gy[t];
    }
    vx += dt * fx;
    vy += dt * fy;
    px += dt * vx;
    py += dt * vy;
  }
};

/// topocoll's grid with the lattice's starting state; lattice index of each vertex.
Complex generic_grid(std::size_t n, std::vector<std::size_t>& lattice_of) {
  Complex c = grid(static_cast<CellId>(n), static_cast<CellId>(n), 1.0);
  auto px = c.field(0, "px").values<double>(), py = c.field(0, "py").values<double>();
  lattice_of.resize(px.size());
  for (std::size_t v = 0; v < px.size(); ++v) {
    const auto i = static_cast<std::size_t>(std::lround(px[v])),
               j = static_cast<std::size_t>(std::lround(py[v]));
    lattice_of[v] = i + (n + 1) * j;
    px[v] += ripple_x(i, j);
    py[v] += ripple_y(i, j);
  }
  return c;
}

MechanicsOptions generic_options(Precision precision, int threads) {
  MechanicsOptions o;
  o.springs.sides = {k, mu};
  o.springs.diagonals = {k, mu};
  o.springs.rest_start = side;  // the diagonals rest at sqrt(2): the squares' diagonal
  o.integrator.integrator = Integrator::symplectic_euler;
  o.integrator.set_dt(dt);
  o.threads = threads;
  o.precision = precision;
  return o;
}

template <class Step>
double seconds_per_step(Step&& step, int steps, int repeats) {
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r)
    times.push_back(bench::seconds_of([&] {
                      for (int s = 0; s < steps; ++s) step();
                    }) /
                    steps);
  return bench::median(times);
}

double largest_difference(const Complex& c, const std::vector<std::size_t>& lattice_of, const Lattice& s) {
  auto px = c.field(0, "px").values<const double>(), py = c.field(0, "py").values<const double>();
  double worst = 0;
  for (std::size_t v = 0; v < px.size(); ++v)
    worst = std::max(worst, std::hypot(px[v] - s.px[lattice_of[v]], py[v] - s.py[lattice_of[v]]));
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes = {127, 1023};
  int repeats = 7, threads = 1;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes")) {
      sizes.clear();
      for (char* t = std::strtok(argv[++i], ","); t; t = std::strtok(nullptr, ","))
        sizes.push_back(static_cast<std::size_t>(std::atol(t)));
    } else if (!std::strcmp(argv[i], "--repeats")) {
      repeats = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--threads")) {
      threads = std::atoi(argv[++i]);
    }
  }
  std::printf(
      "symplectic Euler step on n x n grids of squares, sides and diagonals as springs; ns per spring,\n");
  std::printf("medians of %d repeats; topocoll on %d thread(s), the stencil and Eigen versions on one.\n\n",
              repeats, threads);
  std::printf("%9s %9s %11s %11s %11s %11s %9s %9s %11s\n", "grid", "springs", "topo f64", "topo f32",
              "stencil", "Eigen", "f64/sten", "f32/sten", "|dp| f64");
  double worst = 0;
  for (std::size_t n : sizes) {
    const int steps = std::max(1, static_cast<int>(2000000 / (n * n)));
    std::vector<std::size_t> lattice_of;
    Complex c64 = generic_grid(n, lattice_of), c32 = generic_grid(n, lattice_of);
    Mechanics m64(c64, generic_options(Precision::float64, threads));
    Mechanics m32(c32, generic_options(Precision::float32, threads));
    Lattice stencil(n), eigen(n);
    const EigenStep eigen_step(eigen);
    const double springs = static_cast<double>(m64.network().springs());
    Mechanics::Run run;
    run.max_steps = steps;
    // Rounds interleave the four, so that a slow spell of the machine hits them alike.
    std::vector<double> r64, r32, rs, re;
    for (int r = 0; r < repeats; ++r) {
      r64.push_back(seconds_per_step([&] { m64.run(run); }, 1, 1) / steps);
      r32.push_back(seconds_per_step([&] { m32.run(run); }, 1, 1) / steps);
      rs.push_back(seconds_per_step([&] { stencil_step(stencil); }, steps, 1));
      re.push_back(seconds_per_step([&] { eigen_step.step(eigen); }, steps, 1));
    }
    const double t64 = bench::median(r64), t32 = bench::median(r32), ts = bench::median(rs),
                 te = bench::median(re);
    const double ns = 1e9 / springs;
    worst = std::max(worst, t64 / ts);
    std::printf("%9s %9.0f %11.2f %11.2f %11.2f %11.2f %9.2f %9.2f %11.1e\n",
                (std::to_string(n) + "x" + std::to_string(n)).c_str(), springs, t64 * ns, t32 * ns, ts * ns,
                te * ns, t64 / ts, t32 / ts, largest_difference(c64, lattice_of, stencil));
  }
  std::printf(
      "\n|dp| f64: the largest distance between topocoll's float64 positions and the stencil's after the\n");
  std::printf(
      "same steps (the sums run in another order). Goal: topocoll within 1.5x of the stencil per spring;\n");
  std::printf("worst float64 ratio here %.2fx: %s\n", worst, worst <= 1.5 ? "met" : "MISSED");
  return 0;
}
