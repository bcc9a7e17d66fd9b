// The MGS front end:
//  1. parse + check + compile examples/mgs/neurulation.mgs (goal <= 5 ms);
//  2. rules written as MGS text beside the same rules built in C++ (models::, the IR
//     the Python builder also makes) and beside the built-in kernel where there is
//     one, in the same run, rounds interleaved: the token on a ring of cubes, Life
//     on a grid, the paper's spring and integration rules on a sheet (beside the
//     Mechanics' paper_euler step). Goal: text within 1.05x of built, since both
//     are the same IR (no interpreter per cell).
//
//   bench_mgs [--repeats N] [--file examples/mgs/neurulation.mgs]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "measure.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

const char* token_text = R"(
trans <3,2> token = {
  forward = 'back, 'token, 'cell => 'cell, 'back, 'token ;
  turn = 'back, 'token => 'token, 'back
};;)";

const char* life_text = R"(
trans <2,0> life = {
  life = c => let n = neighborsfold(fun x n -> n + (if x.alive then 1 else 0 fi), 0, c) in
              c + { alive = n == 3 || (c.alive && n == 2) }
};;)";

const char* mechanics_text = R"(
record Vertex = { px:float, py:float, pz:float, vx:float, vy:float, vz:float,
                  ax:float, ay:float, az:float, m:float };;
record Edge = { k:float, L0:float, mu:float, vL:float, vi:cell, vj:cell };;
trans <1,0> update_spring = {
  spring = e:Edge =>
    let vi = self.(e.vi) and vj = self.(e.vj) in
    let dx = vj.px - vi.px and dy = vj.py - vi.py and dz = vj.pz - vi.pz in
    let L = sqrt(dx * dx + dy * dy + dz * dz) in
    let vL = ((vj.vx - vi.vx) * dx + (vj.vy - vi.vy) * dy + (vj.vz - vi.vz) * dz) / L in
    let f = e.k * (e.L0 - L) - e.mu * vL in
    e + { vL = vL, fx = f * (dx / L), fy = f * (dy / L), fz = f * (dz / L) }
};;
trans <0,1> integration [delta_t = 0.01] = {
  euler = vi:Vertex =>
    let forces = cofacesfold(fun e acc ->
        if vi == e.vi then { fx = acc.fx - e.fx, fy = acc.fy - e.fy, fz = acc.fz - e.fz }
        else { fx = acc.fx + e.fx, fy = acc.fy + e.fy, fz = acc.fz + e.fz } fi,
      { fx = 0.0, fy = 0.0, fz = 0.0 }, vi) in
    vi + { ax = forces.fx / vi.m, vx = vi.vx + delta_t * vi.ax, px = vi.px + delta_t * vi.vx,
           ay = forces.fy / vi.m, vy = vi.vy + delta_t * vi.ay, py = vi.py + delta_t * vi.vy,
           az = forces.fz / vi.m, vz = vi.vz + delta_t * vi.az, pz = vi.pz + delta_t * vi.vz }
};;)";

/// Median seconds per call of each of `runs`, their rounds interleaved so that the
/// machine's drift falls on all of them alike.
std::vector<double> interleaved(int repeats, const std::vector<std::function<double()>>& runs) {
  std::vector<std::vector<double>> t(runs.size());
  for (int r = 0; r < repeats; ++r)
    for (std::size_t k = 0; k < runs.size(); ++k) t[k].push_back(runs[k]());
  std::vector<double> out;
  for (auto& v : t) out.push_back(bench::median(v));
  return out;
}

double per_step(Complex& c, const rewrite::CompiledTransformation& t, int steps) {
  ApplyOptions o;
  o.iterations = steps;
  o.threads = 1;
  const auto t0 = Clock::now();
  apply(c, t, o);
  return seconds_since(t0) / steps;
}

Complex token_ring(CellId n) {
  Complex c = closed_ring_of_cubes(n, 1);
  c.fields(3).add("value", FieldType::symbol());
  SymbolTable& s = c.values().symbols();
  for (CellId v = 0; v < n; ++v) c.values().set(3, v, "value", s.intern("cell"));
  c.values().set(3, 0, "value", s.intern("back"));
  c.values().set(3, 1, "value", s.intern("token"));
  return c;
}

Complex life_grid(CellId n) {
  Complex c = grid(n, n);
  auto alive = c.fields(2).add("alive", FieldType::boolean(), true).values<std::uint8_t>();
  std::uint64_t x = 12345;
  for (auto& a : alive) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    a = (x >> 33) % 3 == 0 ? 1 : 0;
  }
  return c;
}

Complex mechanics_sheet(CellId nx, CellId ny) {
  Complex c = sheet(nx, ny);
  models::declare_mechanics_records(c.values(), 3);
  ApplyOptions once;
  once.threads = 1;
  apply(c, rewrite::CompiledTransformation(models::init_vertices(3), c), once);
  apply(c, rewrite::CompiledTransformation(models::init_edges(3), c), once);
  auto pz = c.field(0, "pz").values<double>();
  for (std::size_t v = 0; v < pz.size(); v += 7)
    pz[v] += 0.05;  // out of rest, so that forces are not all zero
  return c;
}

void row(const char* name, const char* size, double text, double built, const char* baseline_name,
         double baseline) {
  std::printf("%-22s %-10s %12.2f %12.2f %8.3f", name, size, text * 1e6, built * 1e6, text / built);
  if (baseline > 0) std::printf("   %s %.2f us (text %.1fx)", baseline_name, baseline * 1e6, text / baseline);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 9;
  std::string file = "examples/mgs/neurulation.mgs";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc)
      repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--file") && i + 1 < argc)
      file = argv[++i];
  }
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "bench_mgs: cannot read %s (run from the checkout, or give --file)\n", file.c_str());
    return 1;
  }
  std::stringstream text;
  text << in.rdbuf();
  const std::string source = text.str();

  // 1. Compile time: parse, check, lower every declaration.
  std::vector<double> compile;
  for (int r = 0; r < std::max(repeats, 21); ++r) {
    const auto t0 = Clock::now();
    const lang::Program p = lang::compile(source, file);
    compile.push_back(seconds_since(t0));
  }
  const double compile_s = bench::median(compile);
  std::printf(
      "bench_mgs: parse + check + compile %s (%zu bytes): median %.3f ms of %zu (goal <= 5 ms: %s)\n\n",
      file.c_str(), source.size(), compile_s * 1e3, compile.size(), compile_s <= 5e-3 ? "met" : "MISSED");

  // 2. Text beside built, per step, 1 thread.
  std::printf("per step, 1 thread, medians of %d interleaved rounds\n", repeats);
  std::printf("%-22s %-10s %12s %12s %8s\n", "rules", "size", "text us", "built us", "ratio");
  double worst = 0;
  {
    const lang::Program p = lang::compile(token_text);
    Complex a = token_ring(100000), b = token_ring(100000);
    const rewrite::CompiledTransformation text_t(*p.transformation("token"), a),
        built(models::token(3, 2), b);
    const auto t = interleaved(
        repeats, {[&] { return per_step(a, text_t, 200); }, [&] { return per_step(b, built, 200); }});
    row("token (<3,2>)", "10^5 cubes", t[0], t[1], "", 0);
    worst = std::max(worst, t[0] / t[1]);
  }
  {
    const lang::Program p = lang::compile(life_text);
    Complex a = life_grid(300), b = life_grid(300);
    const rewrite::CompiledTransformation text_t(*p.transformation("life"), a),
        built(models::game_of_life("alive"), b);
    const auto t =
        interleaved(repeats, {[&] { return per_step(a, text_t, 5); }, [&] { return per_step(b, built, 5); }});
    row("Life (<2,0>)", "300x300", t[0], t[1], "", 0);
    worst = std::max(worst, t[0] / t[1]);
  }
  {
    const lang::Program p = lang::compile(mechanics_text);
    Complex a = mechanics_sheet(100, 10), b = mechanics_sheet(100, 10), k = mechanics_sheet(100, 10);
    const rewrite::CompiledTransformation ta(*p.transformation("update_spring"), a),
        tb(*p.transformation("integration"), a);
    const rewrite::CompiledTransformation ba(models::update_spring(3), b), bb(models::integration(3), b);
    MechanicsOptions mo;
    mo.springs.with_diagonals = false;  // the rules have the sides only
    mo.threads = 1;
    Mechanics kernel(k, mo);
    auto two = [](Complex& c, const rewrite::CompiledTransformation& s,
                  const rewrite::CompiledTransformation& i) {
      return per_step(c, s, 20) + per_step(c, i, 20);
    };
    const auto t = interleaved(repeats, {[&] { return two(a, ta, tb); }, [&] { return two(b, ba, bb); },
                                         [&] {
                                           const auto t0 = Clock::now();
                                           Mechanics::Run run;
                                           run.max_steps = 20;
                                           kernel.run(run);
                                           return seconds_since(t0) / 20;
                                         }});
    row("spring + integration", "100x10", t[0], t[1], "Mechanics paper_euler", t[2]);
    worst = std::max(worst, t[0] / t[1]);
  }
  std::printf(
      "\ngoal: text within 1.05x of the same rules built in C++ (the IR the Python builder makes): worst "
      "%.3fx, %s\n",
      worst, worst <= 1.05 ? "met" : "MISSED");
  return 0;
}
