// Path transformations: the token's step time from the 20x2 sheet to 1000x1000
// (the plan anchors on the symbol index, so it should stay flat); Game of Life on a
// grid against a naive matcher kept here as the baseline (it enumerates the paths
// from every cell with no plan and interprets the rule tree cell by cell); and the
// paper's update_spring + integration as generic transformations against the
// built-in mass-spring kernel. NumPy and NetworkX versions of the Life step are in
// bench_life.py.
//
//   bench_pattern [--token 20x2,100x10,316x316,1000x1000] [--life 1000] [--naive 300]
//                 [--springs 316] [--repeats 5] [--threads 1,2]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;

namespace {

// -- Token ---------------------------------------------------------------------------

/// Microseconds per token step on sheet(nx, ny): row j = 0 is the track.
double token_step_us(CellId nx, CellId ny, int steps) {
  Complex c = sheet(nx, ny);
  c.fields(3).add("value", FieldType::symbol());
  auto v = c.field(3, "value").values<std::int32_t>();
  const std::int32_t cell = c.values().symbols().intern("cell").id,
                     wall = c.values().symbols().intern("wall").id;
  for (CellId k = 0; k < c.count(3); ++k) v[static_cast<std::size_t>(k)] = k % ny == 0 ? cell : wall;
  c.values().set(3, 0, "value", c.values().symbols().intern("back"));
  c.values().set(3, ny, "value", c.values().symbols().intern("token"));
  const CompiledTransformation token(models::token(), c);
  ApplyOptions o;
  o.threads = 1;
  apply(c, token, o);  // the views and the symbol index are built once, outside the timing
  std::vector<double> per_call;
  for (int rep = 0; rep < 5; ++rep)
    per_call.push_back(bench::seconds_of([&] {
                         for (int s = 0; s < steps; ++s) apply(c, token, o);
                       }) /
                       steps);
  return bench::median(per_call) * 1e6;
}

// -- Life: a naive matcher and interpreter -------------------------------------------

/// A value during naive interpretation.
struct V {
  bool real = false;
  double f = 0;
  std::int64_t i = 0;
  double as_f() const { return real ? f : static_cast<double>(i); }
};

/// Interprets an expression for one match, cell by cell: fields read through the
/// values API, neighbours found by walking the incidence, no compiled plan.
class Naive {
 public:
  explicit Naive(const Complex& c, int n, int p) : c_(c), n_(n), p_(p) {}

  std::vector<Index> neighbours(Index cell) const {
    std::set<Index> out;
    for (Index v : c_.incident(n_, cell, p_))
      for (Index other : c_.incident(p_, v, n_))
        if (other != cell) out.insert(other);
    return {out.begin(), out.end()};
  }

  V eval(const Expr& e, Index cell, const std::vector<V>* acc, const std::vector<std::string>* names,
         Index item) const {
    using K = ExprNode::Kind;
    switch (e->kind) {
      case K::constant:
        return from(e->value);
      case K::field:
        return from(c_.values().get(n_, cell, e->name));
      case K::item_field:
        return from(c_.values().get(n_, item, e->name));
      case K::accumulator: {
        const auto pos = std::find(names->begin(), names->end(), e->name) - names->begin();
        return (*acc)[static_cast<std::size_t>(pos)];
      }
      case K::fold_result: {
        const Expr& f = e->args[0];
        const std::size_t k = f->names.size();
        std::vector<V> a;
        for (std::size_t x = 0; x < k; ++x) a.push_back(eval(f->args[x], cell, acc, names, item));
        for (Index nb : neighbours(cell)) {
          std::vector<V> next;
          for (std::size_t x = 0; x < k; ++x) next.push_back(eval(f->args[k + x], cell, &a, &f->names, nb));
          a = next;
        }
        const auto pos = std::find(f->names.begin(), f->names.end(), e->name) - f->names.begin();
        return a[static_cast<std::size_t>(pos)];
      }
      case K::select: {
        const V cond = eval(e->args[0], cell, acc, names, item);
        return eval(e->args[cond.i ? 1 : 2], cell, acc, names, item);
      }
      case K::binary: {
        const V x = eval(e->args[0], cell, acc, names, item), y = eval(e->args[1], cell, acc, names, item);
        V r;
        const bool real = x.real || y.real;
        switch (e->op) {
          case Op::add:
            if (real)
              r = {true, x.as_f() + y.as_f(), 0};
            else
              r.i = x.i + y.i;
            return r;
          case Op::eq:
            r.i = real ? x.as_f() == y.as_f() : x.i == y.i;
            return r;
          case Op::logical_and:
            r.i = x.i && y.i;
            return r;
          case Op::logical_or:
            r.i = x.i || y.i;
            return r;
          default:
            throw std::runtime_error("naive: operator not supported");
        }
      }
      default:
        throw std::runtime_error("naive: expression not supported");
    }
  }

  static V from(const Value& v) {
    if (const double* f = std::get_if<double>(&v)) return {true, *f, 0};
    if (const bool* b = std::get_if<bool>(&v)) return {false, 0, *b ? 1 : 0};
    if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) return {false, 0, *i};
    throw std::runtime_error("naive: value type not supported");
  }

 private:
  const Complex& c_;
  int n_, p_;
};

/// One maximal-parallel step of a single-element rule, naively: every cell is a
/// candidate path, tested and rewritten through the interpreter.
void naive_step(Complex& c, const Transformation& t) {
  const Rule& rule = t.rules.at(0);
  const Naive naive(c, t.n, t.p);
  std::vector<std::pair<Index, Record>> writes;
  for (CellId cell = 0; cell < c.count(t.n); ++cell) {
    Record r;
    for (const auto& [field, e] : rule.replacement[0].assignments) {
      const V v = naive.eval(e, static_cast<Index>(cell), nullptr, nullptr, -1);
      r.set(field, v.real ? Value(v.f) : Value(v.i != 0));
    }
    writes.emplace_back(static_cast<Index>(cell), std::move(r));
  }
  for (auto& [cell, r] : writes) c.values().fuse(t.n, cell, r);
}

Complex life_grid(CellId n) {
  Complex g = grid(n, n);
  g.fields(2).add("alive", FieldType::boolean());
  auto a = g.field(2, "alive").values<std::uint8_t>();
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = ((i * 2654435761u) >> 7) % 3 == 0;
  return g;
}

double life_seconds(CellId n, int threads, int steps) {
  Complex g = life_grid(n);
  const CompiledTransformation life(models::game_of_life(), g);
  ApplyOptions o;
  o.threads = threads;
  apply(g, life, o);
  o.iterations = steps;
  return bench::seconds_of([&] { apply(g, life, o); }) / steps;
}

double naive_life_seconds(CellId n) {
  Complex g = life_grid(n);
  const Transformation t = models::game_of_life();
  // The naive step and the compiled one agree (checked, not timed).
  Complex check = life_grid(std::min<CellId>(n, 40));
  Complex reference = life_grid(std::min<CellId>(n, 40));
  naive_step(check, t);
  apply(reference, CompiledTransformation(t, reference));
  const auto a = check.field(2, "alive").values<const std::uint8_t>();
  const auto b = reference.field(2, "alive").values<const std::uint8_t>();
  if (!std::equal(a.begin(), a.end(), b.begin()))
    throw std::runtime_error("naive and compiled Life disagree");
  return bench::seconds_of([&] { naive_step(g, t); });
}

// -- Springs -------------------------------------------------------------------------

struct SpringTimes {
  double rules = 0, builtin = 0, difference = 0;
};

SpringTimes spring_seconds(CellId n, int threads, int steps) {
  Complex c = sheet(n, n);
  models::declare_mechanics_records(c.values(), 3);
  apply(c, CompiledTransformation(models::init_vertices(3), c));
  apply(c, CompiledTransformation(models::init_edges(3), c));
  // Disturbed, so that the springs work.
  auto pz = c.field(0, "pz").values<double>();
  for (std::size_t v = 0; v < pz.size(); ++v) pz[v] += 0.05 * std::sin(0.37 * static_cast<double>(v));
  Complex builtin = c.copy();
  const CompiledTransformation spring(models::update_spring(3), c), integration(models::integration(3), c);
  ApplyOptions o;
  o.threads = threads;
  MechanicsOptions m;
  m.springs.sides = {10.0, 2.0};
  m.springs.with_diagonals = false;
  m.springs.rest_start_field = "L0";
  m.integrator.integrator = Integrator::paper_euler;
  m.integrator.set_dt(0.01);
  m.threads = threads;
  Mechanics mechanics(builtin, m);
  SpringTimes t;
  t.rules = bench::seconds_of([&] {
              for (int s = 0; s < steps; ++s) {
                apply(c, spring, o);
                apply(c, integration, o);
              }
            }) /
            steps;
  t.builtin = bench::seconds_of([&] {
                for (int s = 0; s < steps; ++s) mechanics.step();
              }) /
              steps;
  auto a = c.field(0, "px").values<const double>(), b = builtin.field(0, "px").values<const double>();
  for (std::size_t v = 0; v < a.size(); ++v) t.difference = std::max(t.difference, std::abs(a[v] - b[v]));
  return t;
}

/// The median of `repeats` child runs of a measurement returning several numbers.
template <class F>
std::vector<double> medians(int repeats, std::size_t k, F&& f) {
  std::vector<std::vector<double>> runs(k);
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> got;
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      const std::vector<double> v = f();
      if (write(fds[1], v.data(), v.size() * sizeof(double)) !=
          static_cast<ssize_t>(v.size() * sizeof(double)))
        _exit(2);
      _exit(0);
    }
    close(fds[1]);
    std::vector<double> v(k);
    const auto n = read(fds[0], v.data(), k * sizeof(double));
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (n != static_cast<ssize_t>(k * sizeof(double)) || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
      throw std::runtime_error("a measurement failed");
    for (std::size_t i = 0; i < k; ++i) runs[i].push_back(v[i]);
  }
  std::vector<double> out;
  for (auto& r : runs) out.push_back(bench::median(r));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string token_sizes = "20x2,100x10,316x316,1000x1000";
  CellId life_n = 1000, naive_n = 300, spring_n = 316;
  int repeats = 5;
  std::vector<int> threads{1, 2};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--token")
      token_sizes = next();
    else if (a == "--life")
      life_n = std::stoll(next());
    else if (a == "--naive")
      naive_n = std::stoll(next());
    else if (a == "--springs")
      spring_n = std::stoll(next());
    else if (a == "--repeats")
      repeats = std::stoi(next());
    else if (a == "--threads")
      threads = bench::parse_ints(next());
    else {
      std::fprintf(stderr,
                   "usage: bench_pattern [--token 20x2,...] [--life N] [--naive N] [--springs N] [--repeats "
                   "R] [--threads 1,2]\n");
      return 2;
    }
  }

  std::printf("== token: one step (one apply call), 1 thread; median of %d runs\n", repeats);
  std::printf("%-12s %10s %12s %12s %8s\n", "sheet", "volumes", "us/step", "vs smallest", "goal");
  double smallest = 0;
  for (auto [nx, ny] : bench::parse_sizes(token_sizes)) {
    const int steps = 4000;
    const double us =
        medians(repeats, 1, [&] { return std::vector<double>{token_step_us(nx, ny, steps)}; })[0];
    if (smallest == 0) smallest = us;
    std::printf("%-12s %10lld %12.2f %11.2fx %8s\n", (std::to_string(nx) + "x" + std::to_string(ny)).c_str(),
                static_cast<long long>(nx * ny), us, us / smallest, "<= 2x");
    std::fflush(stdout);
  }

  std::printf(
      "\n== Game of Life, %lldx%lld grid (neighborsfold over the 0-neighbourhood); median of %d runs\n",
      static_cast<long long>(life_n), static_cast<long long>(life_n), repeats);
  const double cells = static_cast<double>(life_n * life_n);
  const double naive = medians(std::max(1, repeats / 2), 1,
                               [&] { return std::vector<double>{naive_life_seconds(naive_n)}; })[0];
  const double naive_rate = static_cast<double>(naive_n * naive_n) / naive;
  std::printf("%-34s %12s %16s %12s\n", "", "ms/step", "cell-updates/s", "vs naive");
  std::printf("%-34s %12.1f %16.3g %12s\n",
              ("naive matcher (" + std::to_string(naive_n) + "^2 grid)").c_str(), naive * 1e3, naive_rate,
              "1x");
  std::vector<double> rates;
  for (int t : threads) {
    const double s = medians(repeats, 1, [&] { return std::vector<double>{life_seconds(life_n, t, 20)}; })[0];
    rates.push_back(cells / s);
    std::printf("%-34s %12.2f %16.3g %11.0fx\n",
                ("topocoll, " + std::to_string(t) + " thread" + (t > 1 ? "s" : "")).c_str(), s * 1e3,
                cells / s, cells / s / naive_rate);
  }
  if (rates.size() >= 2)
    std::printf(
        "speed-up 1 -> %d threads: %.2fx (goal >= 1.7x); %d threads: %.3g cell-updates/s (goal >= 1e8)\n",
        threads[1], rates[1] / rates[0], threads[1], rates[1]);

  std::printf(
      "\n== update_spring + integration as transformations vs the built-in paper_euler, sheet %lldx%lld "
      "(sides only); median of %d runs\n",
      static_cast<long long>(spring_n), static_cast<long long>(spring_n), repeats);
  std::printf("%-10s %14s %14s %10s %8s %14s\n", "threads", "rules ms/step", "built-in", "ratio", "goal",
              "|dpx| after");
  for (int t : threads) {
    const auto v = medians(repeats, 3, [&] {
      const SpringTimes s = spring_seconds(spring_n, t, 10);
      return std::vector<double>{s.rules, s.builtin, s.difference};
    });
    std::printf("%-10d %14.2f %14.2f %9.2fx %8s %14.2e\n", t, v[0] * 1e3, v[1] * 1e3, v[0] / v[1], "<= 3x",
                v[2]);
  }
  return 0;
}
