// Patch transformations (rewriting the topology itself):
//  1. the paper's surgery on sheets curled onto a cylinder until their two end faces
//     coincide: apply(surgery) per merged face pair, split into matching
//     (CompiledPatch::match alone) and the commit (Complex::sew of the same pairs),
//     beside raw CGAL sewing the same facing darts of the same map type with sew<3>
//     (and, for scale, raw CGAL finding the facing faces by their points first);
//  2. Sierpinski generations from one triangle: the time of each refine level and the
//     peak memory of a process that has run that many generations;
//  3. Loop subdivision of the icosahedron: per level, time and faces created per
//     second on 1 and 2 threads, beside CGAL's own Subdivision_method_3::Loop_subdivision
//     on a Surface_mesh of the same icosahedron;
//  4. where a refine level spends its time (before rules, compiling, matching,
//     committing each patch, after rules, rebuilding the view);
//  5. one local edit (a death, a face split) on sheets from 20x2 to 1000x1000 beside
//     Complex::copy, the rollback copy an edit used to make;
//  6. the springs after one local edit: update_springs beside a full compile and a
//     mechanics step, on the same sheets;
//  7. the surgery patch tried on a flat sheet right after a local edit, beside the
//     same try with no edit in between.
// The flagship scene end to end is bench_scene.cpp (the scene module's bench).
//
//   bench_patch [--repeats N] [--sizes 20x2,100x10,316x316,1000x100] [--generations 14]
//               [--levels 8] [--threads 1,2] [--limit-seconds 120] [--limit-gb 12]
//               [--only surgery,sierpinski,loop,phases,edit,springs,match]
#include <sys/resource.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/subdivision_method_3.h>

#include "complex/map_backend.hpp"
#include "measure.hpp"
#include "raw_cgal.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

using namespace topocoll;
using namespace topocoll::rewrite;
using Map = topocoll::detail::Lcc<3>;
using Dart = Map::Dart_handle;

namespace {

/// Peak resident memory of this process (VmHWM), bytes.
double peak_rss_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) * 1024.0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) * 1024.0;
}

// -- Children ------------------------------------------------------------------------

struct ChildLimits {
  int seconds = 0;   ///< 0: none (SIGALRM kills the child after this)
  double bytes = 0;  ///< 0: none (RLIMIT_AS: allocations fail beyond this)
};

/// The numbers a child returned, or why it did not.
struct ChildResult {
  std::vector<double> values;
  std::string failure;  ///< empty: it worked
};

/// Runs `f` in a forked child (so that its peak memory is its own) under `limits`.
template <class F>
ChildResult in_child(const ChildLimits& limits, F&& f) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    if (limits.bytes > 0) {
      rlimit r{static_cast<rlim_t>(limits.bytes), static_cast<rlim_t>(limits.bytes)};
      setrlimit(RLIMIT_AS, &r);
    }
    if (limits.seconds > 0) alarm(static_cast<unsigned>(limits.seconds));
    std::vector<double> v;
    try {
      v = f();
    } catch (const std::bad_alloc&) {
      _exit(3);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "measurement failed: %s\n", e.what());
      _exit(4);
    }
    const std::size_t n = v.size();
    if (write(fds[1], &n, sizeof n) != sizeof n) _exit(2);
    if (n && write(fds[1], v.data(), n * sizeof(double)) != static_cast<ssize_t>(n * sizeof(double)))
      _exit(2);
    _exit(0);
  }
  close(fds[1]);
  ChildResult out;
  std::size_t n = 0;
  auto got = read(fds[0], &n, sizeof n);
  if (got == sizeof n) {
    out.values.resize(n);
    std::size_t at = 0;
    while (at < n * sizeof(double)) {
      const auto r = read(fds[0], reinterpret_cast<char*>(out.values.data()) + at, n * sizeof(double) - at);
      if (r <= 0) break;
      at += static_cast<std::size_t>(r);
    }
    if (at != n * sizeof(double)) out.failure = "short read";
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    out.failure = s == SIGALRM
                      ? "stopped by its time limit (--limit-seconds " + std::to_string(limits.seconds) + ")"
                  : s == SIGKILL ? "killed (SIGKILL: out of memory?)"
                                 : std::string("killed by signal ") + strsignal(s);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 3) {
    out.failure = "out of memory (an allocation failed under --limit-gb)";
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    out.failure = "failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")";
  } else if (got != sizeof n && out.failure.empty()) {
    out.failure = "no result";
  }
  return out;
}

/// Median, element by element, of `repeats` child runs; failure: the first one.
template <class F>
ChildResult medians(int repeats, const ChildLimits& limits, F&& f) {
  std::vector<std::vector<double>> runs;
  for (int r = 0; r < repeats; ++r) {
    ChildResult c = in_child(limits, f);
    if (!c.failure.empty()) return c;
    runs.push_back(std::move(c.values));
  }
  ChildResult out;
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    std::vector<double> v;
    for (const auto& run : runs) v.push_back(run[i]);
    out.values.push_back(bench::median(v));
  }
  return out;
}

// -- 1. Surgery ----------------------------------------------------------------------

/// sheet(nx, ny) with its vertices on the cylinder of the closed ring (the end faces
/// x = 0 and x = nx coincide).
Complex curled_sheet(CellId nx, CellId ny) {
  Complex c = sheet(nx, ny);
  auto px = c.field(0, "px").values<double>(), py = c.field(0, "py").values<double>(),
       pz = c.field(0, "pz").values<double>();
  for (CellId i = 0; i <= nx; ++i)
    for (CellId j = 0; j <= ny; ++j)
      for (int k = 0; k < 2; ++k) {
        const auto w = wedge_position(i, j, k, nx, 1.0);
        const auto v = static_cast<std::size_t>((i * (ny + 1) + j) * 2 + k);
        px[v] = w[0];
        py[v] = w[1];
        pz[v] = w[2];
      }
  c.sync_map_points();
  return c;
}

/// Moves the raw map's points (flat, x = i) onto the same cylinder as curled_sheet.
void curl_raw(Map& map, CellId nx) {
  for (auto it = map.attributes<0>().begin(); it != map.attributes<0>().end(); ++it) {
    const auto& p = it->point();
    const auto w =
        wedge_position(static_cast<CellId>(std::lround(p.x())), static_cast<CellId>(std::lround(p.y())),
                       static_cast<int>(std::lround(p.z())), nx, 1.0);
    it->point() = Map::Point(w[0], w[1], w[2]);
  }
}

/// Raw CGAL: the facing dart pairs of the end faces (x = 0 with x = nx), found on the
/// flat map, ready for sew<3>(d1, d2) (origin of d1 where d2 ends).
std::vector<std::pair<Dart, Dart>> raw_end_pairs(Map& map, CellId nx) {
  std::unordered_map<std::int64_t, Dart> at_nx;  // key: (y, z) of a dart's origin on the x = nx face
  std::vector<Dart> at_0;
  auto on_plane = [&](Dart d, double x) {
    for (auto it = map.darts_of_orbit<1>(d).begin(); it != map.darts_of_orbit<1>(d).end(); ++it)
      if (map.point(it).x() != x) return false;
    return true;
  };
  for (auto it = map.one_dart_per_cell<2>().begin(); it != map.one_dart_per_cell<2>().end(); ++it) {
    Dart d = it;
    if (!map.is_free<3>(d)) continue;
    if (on_plane(d, 0))
      at_0.push_back(d);
    else if (on_plane(d, double(nx)))
      for (auto x = map.darts_of_orbit<1>(d).begin(); x != map.darts_of_orbit<1>(d).end(); ++x) {
        const auto& p = map.point(map.beta<1>(x));  // where the dart ends
        at_nx.emplace(std::llround(p.y()) * 2 + std::llround(p.z()), x);
      }
  }
  std::vector<std::pair<Dart, Dart>> out;
  for (Dart d : at_0) {
    const auto& p = map.point(d);
    out.emplace_back(d, at_nx.at(std::llround(p.y()) * 2 + std::llround(p.z())));
  }
  return out;
}

/// Raw CGAL doing the search too: every 3-free 2-cell keyed by its rounded points
/// (at the surgery's epsilon), equal keys sewn. Returns the pairs sewn.
std::size_t raw_find_and_sew(Map& map, double epsilon) {
  auto cell = [&](double x) { return std::llround(x / epsilon); };
  auto vkey = [&](const Map::Point& p) {
    return (static_cast<std::uint64_t>(cell(p.x())) * 73856093u) ^
           (static_cast<std::uint64_t>(cell(p.y())) * 19349663u) ^
           (static_cast<std::uint64_t>(cell(p.z())) * 83492791u);
  };
  std::unordered_map<std::uint64_t, Dart> open;
  std::vector<std::pair<Dart, Dart>> plan;
  for (auto it = map.one_dart_per_cell<2>().begin(); it != map.one_dart_per_cell<2>().end(); ++it) {
    Dart d = it;
    if (!map.is_free<3>(d)) continue;
    std::array<std::uint64_t, 4> k{};
    int i = 0;
    for (auto x = map.darts_of_orbit<1>(d).begin(); x != map.darts_of_orbit<1>(d).end() && i < 4; ++x)
      k[static_cast<std::size_t>(i++)] = vkey(map.point(x));
    std::sort(k.begin(), k.end());
    const std::uint64_t key =
        ((k[0] * 0x9E3779B97F4A7C15ull) ^ k[1]) * 0xBF58476D1CE4E5B9ull ^ (k[2] * 31 + k[3]);
    auto [at, fresh] = open.emplace(key, d);
    if (fresh) continue;
    // Pair the darts by their points: d's origin is where the partner ends.
    Dart d2 = at->second;
    const auto& o = map.point(d);
    auto close = [&](const Map::Point& a, const Map::Point& b) {
      return CGAL::squared_distance(a, b) < epsilon * epsilon;
    };
    int guard = 0;
    while (!close(map.point(map.beta<1>(d2)), o) && guard++ < 4) d2 = map.beta<1>(d2);
    plan.emplace_back(d, d2);
    open.erase(at);
  }
  for (auto [a, b] : plan) map.sew<3>(a, b);
  return plan.size();
}

struct SurgeryRow {
  double view_build = 0, match = 0, apply = 0, sew = 0, view_after = 0, cgal_sew = 0, cgal_find_sew = 0;
};

/// Every surgery measurement on sheet(nx, ny), once; seconds per call.
std::vector<double> surgery_once(const Complex& curled, CellId nx, CellId ny, double epsilon) {
  const Patch surgery = models::surgery(3, epsilon);
  ApplyOptions o;
  o.threads = 1;
  SurgeryRow r;
  {
    // Warm-up (not timed): the first topology edit of a fresh process pays its heap's page faults.
    Complex c = curled.copy();
    apply(c, CompiledPatch(surgery, c), o);
  }
  // The pairs apply commits, as Complex::sew pairs (one per face pair).
  std::vector<SewPair> pairs;
  {
    Complex c = curled.copy();
    const CompiledPatch p(surgery, c);
    r.view_build = bench::seconds_of([&] { c.view(); });
    PatchMatches m;
    r.match = bench::seconds_of([&] { m = p.match(c, {}, 1); });
    std::vector<std::pair<Index, Index>> seen;
    for (std::size_t k = 0; k < m.size(); ++k) {
      const auto cells = m.match(k);  // f1, f2, a1, b1, ...
      const std::pair<Index, Index> key{std::min(cells[0], cells[1]), std::max(cells[0], cells[1])};
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
      seen.push_back(key);
      pairs.push_back({cells[0], cells[1], cells[2], cells[3]});
    }
    if (static_cast<CellId>(pairs.size()) != ny)
      throw std::runtime_error("surgery found " + std::to_string(pairs.size()) + " face pairs, expected " +
                               std::to_string(ny));
  }
  {
    Complex c = curled.copy();
    const CompiledPatch p(surgery, c);
    c.view();
    ApplyResult res;
    r.apply = bench::seconds_of([&] { res = apply(c, p, o); });
    r.view_after = bench::seconds_of([&] { c.view(); });
    if (res.applied[0] != ny)
      throw std::runtime_error("surgery merged " + std::to_string(res.applied[0]) + " pairs");
    const Counts n = c.counts();
    // The closed ring: closed_ring_of_cubes(nx, ny)'s counts.
    if (n[0] != 2 * nx * (ny + 1) || n[2] != 2 * nx * ny + nx * (ny + 1) + nx * ny || n[3] != nx * ny ||
        !c.is_valid())
      throw std::runtime_error("the surgery did not close the sheet into the ring");
  }
  {
    Complex c = curled.copy();
    c.view();
    r.sew = bench::seconds_of([&] { c.sew(pairs); });
    if (c.count(0) != 2 * nx * (ny + 1)) throw std::runtime_error("Complex::sew did not close the ring");
  }
  {
    // Each raw map lives only in its own block: at 1000x1000 one is ~2 GB.
    Map flat;
    bench::raw_cgal_sheet(nx, ny, flat, true);
    const auto darts = raw_end_pairs(flat, nx);
    if (static_cast<CellId>(darts.size()) != ny) throw std::runtime_error("raw: wrong number of end faces");
    for (auto [a, b] : darts)
      if (!flat.is_sewable<3>(a, b)) throw std::runtime_error("raw: end faces not sewable");
    curl_raw(flat, nx);
    r.cgal_sew = bench::seconds_of([&] {
      for (auto [a, b] : darts) flat.sew<3>(a, b);
    });
    if (static_cast<CellId>(flat.number_of_attributes<0>()) != 2 * nx * (ny + 1))
      throw std::runtime_error("raw sew: wrong vertex count");
  }
  {
    Map again;
    bench::raw_cgal_sheet(nx, ny, again, true);
    curl_raw(again, nx);
    std::size_t sewn = 0;
    r.cgal_find_sew = bench::seconds_of([&] { sewn = raw_find_and_sew(again, epsilon); });
    if (static_cast<CellId>(sewn) != ny ||
        static_cast<CellId>(again.number_of_attributes<0>()) != 2 * nx * (ny + 1))
      throw std::runtime_error("raw find+sew: wrong result");
  }
  return {r.view_build, r.match, r.apply, r.sew, r.view_after, r.cgal_sew, r.cgal_find_sew};
}

/// surgery_once `inner` times in this process (each on fresh copies); medians.
std::vector<double> surgery_medians(CellId nx, CellId ny, double epsilon, int inner) {
  const Complex curled = curled_sheet(nx, ny);
  std::vector<std::vector<double>> runs;
  for (int i = 0; i < inner; ++i) runs.push_back(surgery_once(curled, nx, ny, epsilon));
  std::vector<double> out;
  for (std::size_t k = 0; k < runs[0].size(); ++k) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r[k]);
    out.push_back(bench::median(v));
  }
  return out;
}

void surgery_table(const std::vector<std::pair<CellId, CellId>>& sizes, int repeats,
                   const ChildLimits& limits) {
  std::printf(
      "== 1. surgery: sheet nx x ny curled onto the ring's cylinder (end faces x = 0 and x = nx "
      "coincide),\n");
  std::printf(
      "   apply(surgery(3, 0.05)) merges the ny facing face pairs in one step; 1 thread; microseconds per\n");
  std::printf(
      "   merged face pair; medians of %d processes (below 2e4 cubes each takes the median of 2e4/cubes "
      "runs,\n",
      repeats);
  std::printf("   at most 15), every run on fresh copies with their view built (not timed).\n");
  std::printf(
      "   view-bld = building the view of the fresh copy (before apply, not in it); match = "
      "CompiledPatch::match\n");
  std::printf(
      "   alone; sew = Complex::sew of the same pairs, the commit (CGAL sew<3>, merge hooks, id moves,\n");
  std::printf(
      "   values); apply = the whole apply call; view-aft = c.view() after the apply (about 0: the commit\n");
  std::printf("   derives the new view itself, inside sew and apply).\n");
  std::printf(
      "   CGAL sew<3>: raw CGAL, same LCC<3,3> type and id attributes, sew<3> on the same facing darts\n");
  std::printf(
      "   (found before the timer); CGAL find+sew: raw CGAL hashing every boundary face by its rounded\n");
  std::printf("   points first (the search the patch does), then sew<3>.\n");
  std::printf("%-10s %6s | %9s %9s %9s %9s %9s | %9s %9s | %8s %8s %8s | %s\n", "sheet", "pairs", "view-bld",
              "match", "sew", "apply", "view-aft", "CGAL sew", "find+sew", "apply/C", "sew/C", "apply/fs",
              "goal: apply/C <= 2x");
  for (auto [nx, ny] : sizes) {
    const double cubes = double(nx) * double(ny);
    const int reps = cubes > 2e5 ? std::max(1, std::min(repeats, 3)) : std::max(repeats, 3);
    const int inner = static_cast<int>(std::clamp(2e4 / cubes, 1.0, 15.0));
    const ChildResult c = medians(reps, limits, [&] { return surgery_medians(nx, ny, 0.05, inner); });
    const std::string name = std::to_string(nx) + "x" + std::to_string(ny);
    if (!c.failure.empty()) {
      std::printf("%-10s %6lld | %s\n", name.c_str(), static_cast<long long>(ny), c.failure.c_str());
      continue;
    }
    const auto& v = c.values;  // view_build, match, apply, sew, view_after, cgal_sew, cgal_find_sew
    const double us = 1e6 / double(ny);
    std::printf("%-10s %6lld | %9.2f %9.2f %9.2f %9.2f %9.2f | %9.3f %9.2f | %7.0fx %7.0fx %7.1fx | %s\n",
                name.c_str(), static_cast<long long>(ny), v[0] * us, v[1] * us, v[3] * us, v[2] * us,
                v[4] * us, v[5] * us, v[6] * us, v[2] / v[5], v[3] / v[5], v[2] / v[6],
                v[2] / v[5] <= 2 ? "met" : "NOT met");
    std::fflush(stdout);
  }
  std::printf(
      "   apply/C = apply / CGAL sew, sew/C = Complex::sew / CGAL sew, apply/fs = apply / CGAL find+sew;\n");
  std::printf(
      "   apply is about match + sew (binding, choosing the non-overlapping matches and staging are "
      "small).\n");
}

// -- 2. Sierpinski -------------------------------------------------------------------

/// Generation g in a process of its own: g - 1 levels untimed, then level g timed
/// (limited to `limit` seconds from its start). Returns {seconds, peak RSS bytes,
/// faces, vertices, memory_bytes of the complex}.
std::vector<double> sierpinski_generation(int g, int limit) {
  Complex c = triangle();
  const auto scheme = models::sierpinski(2);
  models::refine(c, scheme, g - 1, 1);
  if (limit > 0) alarm(static_cast<unsigned>(limit));
  const double s = bench::seconds_of([&] { models::refine(c, scheme, 1, 1); });
  alarm(0);
  return {s, peak_rss_bytes(), double(c.count(2)), double(c.count(0)), double(c.memory_bytes())};
}

/// Returns the largest generation up to 12 whose level ran in at most 10 s (for the phases).
int sierpinski_table(int generations, int repeats, const ChildLimits& limits) {
  std::printf(
      "\n== 2. Sierpinski: models::refine(triangle(), sierpinski(2), 1 level), 1 thread; generation g runs "
      "in a\n");
  std::printf(
      "   process of its own (g - 1 levels untimed, then level g timed, stopped after %d s); peak = that\n",
      limits.seconds);
  std::printf(
      "   process's VmHWM; time: median of %d runs (1 run once a level takes > 2 s); cumulative = the sum\n",
      repeats);
  std::printf("   of the level times; complex MB = Complex::memory_bytes after the level.\n");
  std::printf("%4s %10s %10s | %10s %10s %9s | %10s %10s\n", "gen", "triangles", "vertices", "level s",
              "cumul. s", "us/tri", "peak MB", "complex MB");
  double cumulative = 0, at12 = -1, peak_last = 0, previous = 0;
  int last = 0, for_phases = 1;
  // The preparation (earlier levels) is bounded by what already ran; the timed level by limits.seconds.
  ChildLimits whole = limits;
  for (int g = 1; g <= generations; ++g) {
    const int reps = previous > 2 ? 1 : repeats;
    whole.seconds = limits.seconds > 0 ? limits.seconds + 2 * static_cast<int>(cumulative) + 10 : 0;
    const ChildResult c = medians(reps, whole, [&] { return sierpinski_generation(g, limits.seconds); });
    if (!c.failure.empty()) {
      const bool timed_out = c.failure.rfind("stopped by its time limit", 0) == 0;
      std::printf(
          "%4d  %s (it would have %.0f triangles); stopping: the largest generation that ran is %d\n", g,
          timed_out ? ("the level did not finish within " + std::to_string(limits.seconds) + " s").c_str()
                    : c.failure.c_str(),
          std::pow(3.0, g), g - 1);
      break;
    }
    const auto& v = c.values;
    cumulative += v[0];
    previous = v[0];
    if (g == 12) at12 = cumulative;
    last = g;
    if (g <= 12 && v[0] <= 10) for_phases = g;
    peak_last = v[1];
    std::printf("%4d %10.0f %10.0f | %10.4f %10.4f %9.3f | %10.1f %10.1f\n", g, v[2], v[3], v[0], cumulative,
                1e6 * v[0] / v[2], v[1] / 1e6, v[4] / 1e6);
    std::fflush(stdout);
  }
  if (at12 >= 0)
    std::printf("goal: generations 1..12 in <= 0.5 s: %.3f s, %s\n", at12, at12 <= 0.5 ? "met" : "NOT met");
  else if (generations >= 12)
    std::printf(
        "goal: generations 1..12 in <= 0.5 s: NOT met (generation 12 did not run; 1..%d took %.1f s)\n", last,
        cumulative);
  if (last >= 14)
    std::printf("goal: 14 generations within 4 GB: peak %.2f GB, %s\n", peak_last / 1e9,
                peak_last <= 4e9 ? "met" : "NOT met");
  else if (generations >= 14)
    std::printf("goal: 14 generations within 4 GB: NOT met (the largest generation that ran is %d)\n", last);
  return for_phases;
}

// -- 3. Loop subdivision -------------------------------------------------------------

/// All levels in one process; per level {seconds, faces after}, then the peak RSS.
std::vector<double> loop_levels(int levels, int threads) {
  Complex c = icosahedron();
  const auto scheme = models::loop_subdivision();
  std::vector<double> out;
  for (int l = 1; l <= levels; ++l) {
    out.push_back(bench::seconds_of([&] { models::refine(c, scheme, 1, threads); }));
    out.push_back(double(c.count(2)));
  }
  if (c.count(2) != 20 * (CellId(1) << (2 * levels))) throw std::runtime_error("loop: wrong face count");
  out.push_back(peak_rss_bytes());
  return out;
}

/// CGAL's Loop subdivision of the same icosahedron (its points and triangles read off
/// topocoll's), one level at a time on a Surface_mesh; per level its seconds, then
/// the peak RSS.
std::vector<double> cgal_loop_levels(int levels) {
  using Kernel = CGAL::Simple_cartesian<double>;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  const Complex ico = icosahedron();
  Mesh mesh;
  std::vector<Mesh::Vertex_index> vertex;
  const auto px = ico.field(0, "px").values<const double>(), py = ico.field(0, "py").values<const double>(),
             pz = ico.field(0, "pz").values<const double>();
  for (std::size_t v = 0; v < px.size(); ++v) vertex.push_back(mesh.add_vertex({px[v], py[v], pz[v]}));
  const auto view = ico.view();
  for (std::size_t f = 0; f < static_cast<std::size_t>(ico.count(2)); ++f) {
    const auto loop = view->loops().row(f);
    mesh.add_face(vertex[static_cast<std::size_t>(loop[0])], vertex[static_cast<std::size_t>(loop[1])],
                  vertex[static_cast<std::size_t>(loop[2])]);
  }
  if (mesh.number_of_faces() != 20) throw std::runtime_error("cgal loop: the icosahedron did not load");
  std::vector<double> out;
  for (int l = 1; l <= levels; ++l)
    out.push_back(bench::seconds_of([&] {
      CGAL::Subdivision_method_3::Loop_subdivision(mesh, CGAL::parameters::number_of_iterations(1));
    }));
  if (mesh.number_of_faces() != 20 * (std::size_t(1) << (2 * levels)))
    throw std::runtime_error("cgal loop: wrong face count");
  out.push_back(peak_rss_bytes());
  return out;
}

void loop_table(int levels, const std::vector<int>& threads, int repeats, const ChildLimits& limits) {
  std::printf(
      "\n== 3. Loop subdivision of icosahedron(): models::refine one level at a time; faces created = "
      "faces\n");
  std::printf(
      "   after - faces before (each triangle becomes 4); medians of %d runs, each in its own process.\n",
      repeats);
  std::vector<std::vector<double>> runs;
  std::vector<std::string> failures;
  for (int t : threads) {
    const ChildResult c = medians(repeats, limits, [&] { return loop_levels(levels, t); });
    failures.push_back(c.failure);
    runs.push_back(c.values);
  }
  const ChildResult cgal = medians(repeats, limits, [&] { return cgal_loop_levels(levels); });
  std::printf("%5s %10s", "level", "faces");
  for (int t : threads) std::printf(" | %9s %12s", ("s " + std::to_string(t) + "t").c_str(), "created/s");
  if (threads.size() >= 2) std::printf(" | %7s", "speedup");
  std::printf(" | %9s %12s %9s\n", "CGAL s", "created/s", "CGAL/1t");
  for (int l = 1; l <= levels; ++l) {
    const double faces = 20.0 * std::pow(4.0, l), created = faces - faces / 4;
    std::printf("%5d %10.0f", l, faces);
    for (std::size_t k = 0; k < threads.size(); ++k) {
      if (!failures[k].empty()) {
        std::printf(" | %22s", failures[k].c_str());
        continue;
      }
      const double s = runs[k][static_cast<std::size_t>(2 * (l - 1))];
      std::printf(" | %9.4f %12.3g", s, created / s);
    }
    if (threads.size() >= 2 && failures[0].empty() && failures[1].empty())
      std::printf(" | %6.2fx", runs[0][static_cast<std::size_t>(2 * (l - 1))] /
                                   runs[1][static_cast<std::size_t>(2 * (l - 1))]);
    if (cgal.failure.empty()) {
      const double cs = cgal.values[static_cast<std::size_t>(l - 1)];
      // How many times faster CGAL creates faces than topocoll on the first thread count.
      const double ratio = failures[0].empty() ? runs[0][static_cast<std::size_t>(2 * (l - 1))] / cs : 0.0;
      std::printf(" | %9.4f %12.3g %8.2fx", cs, created / cs, ratio);
    } else {
      std::printf(" | %32s", cgal.failure.c_str());
    }
    std::printf("\n");
  }
  std::printf("%16s", "total / peak");
  for (std::size_t k = 0; k < threads.size(); ++k) {
    if (!failures[k].empty()) continue;
    double total = 0;
    for (int l = 1; l <= levels; ++l) total += runs[k][static_cast<std::size_t>(2 * (l - 1))];
    std::printf(" | %8.3fs %9.0f MB", total, runs[k].back() / 1e6);
  }
  if (cgal.failure.empty()) {
    double total = 0;
    for (int l = 1; l <= levels; ++l) total += cgal.values[static_cast<std::size_t>(l - 1)];
    const double ours = failures[0].empty() ? [&] {
      double t = 0;
      for (int l = 1; l <= levels; ++l) t += runs[0][static_cast<std::size_t>(2 * (l - 1))];
      return t;
    }()
                                            : 0.0;
    std::printf(" | CGAL %8.3fs %9.0f MB\n", total, cgal.values.back() / 1e6);
    if (ours > 0)
      std::printf("goal: faces created per second within 3x of CGAL's (all levels): %.2fx, %s\n",
                  ours / total, ours / total <= 3 ? "met" : "NOT met");
  } else {
    std::printf("\n");
  }
}

// -- 4. Where a refine level spends its time -----------------------------------------

/// models::refine's level, phase by phase (the same calls; the matching of each patch
/// is timed once alone, before its apply, which matches again).
/// Returns {before, compile edges, match edges, apply edges, view, compile faces,
/// match faces, apply faces, view, after, total (the sum without the lone matches)}.
std::vector<double> refine_phases(Complex& c, const models::Subdivision& scheme, int threads) {
  ApplyOptions o;
  o.threads = threads;
  std::vector<double> t(11, 0.0);
  t[0] = bench::seconds_of([&] {
    for (const Transformation& r : scheme.before) apply(c, CompiledTransformation(r, c), o);
  });
  std::unique_ptr<CompiledPatch> edges, faces;
  t[1] = bench::seconds_of([&] { edges = std::make_unique<CompiledPatch>(scheme.edges, c); });
  t[2] = bench::seconds_of([&] { edges->match(c, {}, threads); });
  t[3] = bench::seconds_of([&] { apply(c, *edges, o); });
  t[4] = bench::seconds_of([&] { c.view(); });
  t[5] = bench::seconds_of([&] { faces = std::make_unique<CompiledPatch>(scheme.faces, c); });
  t[6] = bench::seconds_of([&] { faces->match(c, {}, threads); });
  t[7] = bench::seconds_of([&] { apply(c, *faces, o); });
  t[8] = bench::seconds_of([&] { c.view(); });
  t[9] = bench::seconds_of([&] {
    for (const Transformation& r : scheme.after) apply(c, CompiledTransformation(r, c), o);
  });
  t[10] = t[0] + t[1] + t[3] + t[4] + t[5] + t[7] + t[8] + t[9];
  return t;
}

/// Median microseconds of `count` edits made by `edit(k)`, k = 0..count-1.
double per_edit_us(int count, const std::function<void(int)>& edit) {
  std::vector<double> t;
  for (int k = 0; k < count; ++k) t.push_back(bench::seconds_of([&] { edit(k); }));
  return bench::median(t) * 1e6;
}

/// A diagonal of a 2-cell picked from a spread of them (the first with four
/// vertices or more from there), in one edit.
void split_a_face(Complex& c, int k) {
  c.edit([&](Editor& ed) {
    for (CellId f = (static_cast<CellId>(k) * 7919) % c.count(2);; f = (f + 1) % c.count(2)) {
      const EditCell face = ed.cell(2, f);
      const auto vs = ed.vertices_of(face);
      if (vs.size() < 4) continue;
      ed.split_face(face, vs[0], vs[2]);
      return;
    }
  });
}

void remove_a_volume(Complex& c, int k) {
  const CellId v = (static_cast<CellId>(k) * 7919) % c.count(3);
  c.edit([&](Editor& ed) { ed.remove(ed.cell(3, v)); });
}

/// One local edit on sheets of every size: what a commit costs beyond its
/// operation, which should not grow with the sheet. The baseline is Complex::copy,
/// which every edit used to make to be able to roll back.
void edit_table(const std::vector<std::pair<CellId, CellId>>& sizes, int edits) {
  std::printf(
      "== 5. one local edit per Complex::edit on sheets of cubes (in-process medians of up to %d edits, each "
      "on another cell):\n"
      "   death = remove one volume; split = cut one 2-cell by a diagonal; both with no view, then both with "
      "the complex's\n"
      "   view built (+view: the edit derives the new view from it, taking its unchanged blocks of rows); "
      "held "
      "= death while a\n"
      "   reader holds the old view (the new view shares the old one's spines of blocks: their pointers are "
      "copied); "
      "flat "
      "= then assembling\n"
      "   every flat array of that view (faces, cofaces, loops, signs: what a kernel reading the whole view "
      "pays once per\n"
      "   topology version); copy = Complex::copy, what an edit cost before (its rollback copy)\n",
      edits);
  std::printf("%-10s | %10s | %9s | %9s | %12s | %12s | %10s | %9s | %9s | %10s | %s\n", "sheet", "cubes",
              "death us", "split us", "death+view us", "split+view us", "held us", "flat ms", "copy ms",
              "copy/death", "peak RSS / complex");
  double first = 0, last = 0, first_view = 0, last_view = 0;
  for (const auto& [nx, ny] : sizes) {
    Complex c = sheet(nx, ny);
    // Small sheets have few volumes to remove: four batches of n deaths (and 3 more)
    // take at most two thirds of them.
    const int n = static_cast<int>(std::min<CellId>(edits, c.count(3) / 6));
    const double complex_bytes = static_cast<double>(c.memory_bytes());
    const double peak_before = peak_rss_bytes();
    // Warm-up (not timed): the first edit of a process pays its heap's page faults.
    remove_a_volume(c, n);
    const double death = per_edit_us(n, [&](int k) { remove_a_volume(c, k); });
    const double split = per_edit_us(n, [&](int k) { split_a_face(c, k); });
    const double peak_after = peak_rss_bytes();
    c.view();
    const int held = std::min(n, 25);  // deaths: n warm-up, n, held, held, 3
    const double with_view = per_edit_us(held, [&](int k) {
      remove_a_volume(c, n + 1 + k);
      c.view();
    });
    const double split_view = per_edit_us(held, [&](int k) {
      split_a_face(c, n + 1 + k);
      c.view();
    });
    const double held_view = per_edit_us(held, [&](int k) {
      const auto reader = c.view();
      remove_a_volume(c, 3 * n + k);
      c.view();
    });
    std::vector<double> flats;
    for (int r = 0; r < 3; ++r) {
      remove_a_volume(c, 2 * n + r);
      const auto view = c.view();
      flats.push_back(bench::seconds_of([&] {
        for (int d = 1; d <= 3; ++d) view->faces(d), view->cofaces(d - 1);
        view->loops();
        view->top_orientation();
      }));
    }
    std::vector<double> copies;
    for (int r = 0; r < 3; ++r) copies.push_back(bench::seconds_of([&] { const Complex d = c.copy(); }));
    const double copy_ms = bench::median(copies) * 1e3;
    if (first == 0) first = death, first_view = with_view;
    last = death;
    last_view = with_view;
    std::printf(
        "%4lldx%-5lld | %10lld | %9.1f | %9.1f | %12.1f | %12.1f | %10.1f | %9.2f | %9.2f | %10.0f | %.2f "
        "(edits "
        "added %.0f MB)\n",
        static_cast<long long>(nx), static_cast<long long>(ny), static_cast<long long>(nx * ny), death, split,
        with_view, split_view, held_view, bench::median(flats) * 1e3, copy_ms, copy_ms * 1e3 / death,
        peak_after / complex_bytes, (peak_after - peak_before) / 1e6);
  }
  std::printf(
      "goal: death and split <= 50 us at every size, the largest within 2x of the smallest (death: %.2fx; "
      "with the complex's view: %.2fx)\n\n",
      last / first, last_view / first_view);
}

/// The springs after one local edit: update_springs beside a full compile (what
/// every topology change cost before) and one mechanics step, on sheets of every size.
void springs_table(const std::vector<std::pair<CellId, CellId>>& sizes, int edits) {
  std::printf(
      "== 6. the springs after one local edit (a death) on sheets of cubes, sides and diagonals, rest "
      "lengths\n"
      "   from an edge field; in-process medians of up to %d edits, each on another cell, 1 thread:\n"
      "   edit = Complex::edit and c.view() while the springs hold the view they follow; update = "
      "update_springs\n"
      "   (the springs of the vertices around the changed cells, their blocks of 512 vertices rebuilt);\n"
      "   compile = compile_springs, what every topology change cost before; step = one symplectic Euler "
      "step;\n"
      "   recompiles = updates that compiled afresh because the edit changed more than a quarter of the "
      "vertices\n",
      edits);
  std::printf("%-10s | %10s | %9s | %9s | %8s | %7s | %10s | %10s | %9s | %14s | %s\n", "sheet", "springs",
              "edit us", "update us", "vertices", "blocks", "recompiles", "compile ms", "step ms",
              "compile/update", "update/step");
  double first = 0, last = 0;
  for (const auto& [nx, ny] : sizes) {
    Complex c = sheet(nx, ny);
    set_rest_lengths_to_current(c, "L0");
    MechanicsOptions o;
    o.springs.rest_start_field = "L0";
    o.threads = 1;
    o.integrator.set_dt(1e-3);
    std::vector<double> compiles;
    for (int r = 0; r < 3; ++r)
      compiles.push_back(bench::seconds_of([&] { const SpringNetwork n = compile_springs(c, o.springs); }));
    SpringNetwork net = compile_springs(c, o.springs);
    const int n = static_cast<int>(std::min<CellId>(edits, c.count(3) / 3));
    remove_a_volume(c, n);  // warm-up (not timed)
    update_springs(c, o.springs, net);
    std::vector<double> edit_s, update_s, vertices, blocks;
    int recompiles = 0;
    for (int k = 0; k < n; ++k) {
      edit_s.push_back(bench::seconds_of([&] {
        remove_a_volume(c, k);
        c.view();
      }));
      SpringUpdate u;
      update_s.push_back(bench::seconds_of([&] { u = update_springs(c, o.springs, net); }));
      recompiles += u.recompiled ? 1 : 0;
      vertices.push_back(static_cast<double>(u.vertices));
      blocks.push_back(static_cast<double>(u.blocks));
    }
    Mechanics m(c, o);
    m.step();
    std::vector<double> steps;
    for (int r = 0; r < 5; ++r) steps.push_back(bench::seconds_of([&] { m.step(); }));
    const double update_us = bench::median(update_s) * 1e6, step_ms = bench::median(steps) * 1e3;
    const double compile_ms = bench::median(compiles) * 1e3;
    if (recompiles == 0) {
      if (first == 0) first = update_us;
      last = update_us;
    }
    std::printf(
        "%4lldx%-5lld | %10lld | %9.1f | %9.1f | %8.0f | %7.0f | %6d of %-2d | %10.2f | %9.2f | %13.0fx | "
        "%.4f\n",
        static_cast<long long>(nx), static_cast<long long>(ny), static_cast<long long>(net.springs()),
        bench::median(edit_s) * 1e6, update_us, bench::median(vertices), bench::median(blocks), recompiles, n,
        compile_ms, step_ms, compile_ms * 1e3 / update_us, update_us * 1e-3 / step_ms);
  }
  std::printf(
      "goal: the springs of the touched cells, not all: the update flat across the sheets it does not "
      "recompile,\n"
      "the largest within 2x of the smallest: %.2fx, %s\n\n",
      last / first, last <= 2 * first ? "met" : "NOT met");
}

/// The surgery patch tried on a flat sheet (its end faces far apart: no pair in reach)
/// right after a local edit elsewhere, beside the same try with no edit in between:
/// a patch tried every step should cost what it inspects, edits or not.
void match_after_edit_table(const std::vector<std::pair<CellId, CellId>>& sizes, int tries) {
  std::printf(
      "== 7. the surgery patch tried on a flat sheet of cubes (no pair in reach; it inspects every boundary "
      "face)\n"
      "   with no edit since the last try (steady) and right after a death elsewhere (after edit); "
      "in-process\n"
      "   medians of %d tries, 1 thread\n",
      tries);
  std::printf("%-10s | %14s | %12s | %15s | %s\n", "sheet", "boundary faces", "steady ms", "after edit ms",
              "after / steady");
  double worst = 0;
  const Patch surgery = models::surgery(3, 0.05);
  for (const auto& [nx, ny] : sizes) {
    Complex c = sheet(nx, ny);
    const CompiledPatch p(surgery, c);
    p.match(c, {}, 1);  // warm-up (not timed)
    std::vector<double> steady, after;
    for (int k = 0; k < tries; ++k) {
      steady.push_back(bench::seconds_of([&] { p.match(c, {}, 1); }));
      remove_a_volume(c, k);
      after.push_back(bench::seconds_of([&] { p.match(c, {}, 1); }));
    }
    const double s = bench::median(steady) * 1e3, a = bench::median(after) * 1e3;
    worst = std::max(worst, a / s);
    std::printf("%4lldx%-5lld | %14zu | %12.2f | %15.2f | %.2f\n", static_cast<long long>(nx),
                static_cast<long long>(ny), c.boundary(2).size(), s, a, a / s);
  }
  std::printf(
      "goal: a try right after an edit costs what a steady try costs (within 1.5x): worst %.2fx, %s\n\n",
      worst, worst <= 1.5 ? "met" : "NOT met");
}

void phases_table(int sierpinski_level, int loop_level, int threads, int repeats, const ChildLimits& limits) {
  std::printf(
      "\n== 4. where one refine level goes, %d thread%s (ms; medians of %d runs, each in its own process):\n",
      threads, threads > 1 ? "s" : "", repeats);
  std::printf(
      "   before/after = the scheme's vertex rules; the edges patch puts a vertex in every edge, the "
      "faces\n");
  std::printf(
      "   patch cuts every 2-cell; match = CompiledPatch::match alone (apply then matches again, so the\n");
  std::printf(
      "   commit is roughly apply - match); view = the first c.view() after the patch (0 where the commit\n");
  std::printf("   derived the new view itself); level = the sum of the columns but the lone matches.\n");
  const char* names[11] = {"before",  "compile E", "match E", "apply E", "view E", "compile F",
                           "match F", "apply F",   "view F",  "after",   "level"};
  std::printf("%-22s", "level");
  for (const char* n : names) std::printf(" %9s", n);
  std::printf("\n");
  auto row = [&](const std::string& label, auto make, const models::Subdivision& scheme, int level) {
    const ChildResult c = medians(repeats, limits, [&] {
      Complex x = make();
      models::refine(x, scheme, level - 1, threads);
      return refine_phases(x, scheme, threads);
    });
    std::printf("%-22s", label.c_str());
    if (!c.failure.empty()) {
      std::printf(" %s\n", c.failure.c_str());
      return;
    }
    for (double v : c.values) std::printf(" %9.2f", 1e3 * v);
    std::printf("\n");
    std::fflush(stdout);
  };
  row(
      "sierpinski gen " + std::to_string(sierpinski_level), [] { return triangle(); }, models::sierpinski(2),
      sierpinski_level);
  row(
      "loop level " + std::to_string(loop_level), [] { return icosahedron(); }, models::loop_subdivision(),
      loop_level);
}

std::string machine() {
  std::string model = "unknown CPU";
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  utsname u{};
  uname(&u);
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M", std::localtime(&now));
  return std::string(date) + ", " + u.nodename + ": " + model + ", " +
         std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " cores, " +
         std::to_string(
             static_cast<long long>(sysconf(_SC_PHYS_PAGES) * sysconf(_SC_PAGE_SIZE) / (1 << 20))) +
         " MB";
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "20x2,100x10,316x316,1000x100";
  int repeats = 5, generations = 14, levels = 8;
  std::vector<int> threads{1, 2};
  ChildLimits limits{120, 12e9};
  std::string only = "surgery,sierpinski,loop,phases,edit,springs,match";
  std::string edit_sizes = "20x2,316x316,1000x1000";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--sizes")
      sizes = next();
    else if (a == "--repeats")
      repeats = std::stoi(next());
    else if (a == "--generations")
      generations = std::stoi(next());
    else if (a == "--levels")
      levels = std::stoi(next());
    else if (a == "--threads")
      threads = bench::parse_ints(next());
    else if (a == "--limit-seconds")
      limits.seconds = std::stoi(next());
    else if (a == "--limit-gb")
      limits.bytes = std::stod(next()) * 1e9;
    else if (a == "--only")
      only = next();
    else if (a == "--edit-sizes")
      edit_sizes = next();
    else {
      std::fprintf(stderr,
                   "usage: bench_patch [--repeats N] [--sizes 20x2,...] [--generations N] [--levels N] "
                   "[--threads 1,2] [--edit-sizes 20x2,316x316,1000x1000]\n"
                   "                   [--limit-seconds S] [--limit-gb G] [--only "
                   "surgery,sierpinski,loop,phases,edit,springs,match]\n");
      return 2;
    }
  }
  auto wanted = [&](const char* part) {
    return ("," + only + ",").find(std::string(",") + part + ",") != std::string::npos;
  };
  std::printf("bench_patch, %s\n", machine().c_str());
  std::printf("(each measurement in a child process limited to %d s and %.0f GB of address space)\n\n",
              limits.seconds, limits.bytes / 1e9);
  if (wanted("surgery")) surgery_table(bench::parse_sizes(sizes), repeats, limits);
  int sierpinski_ran = std::min(generations, 12);  // the generation the phases show
  if (wanted("sierpinski")) sierpinski_ran = sierpinski_table(generations, repeats, limits);
  if (wanted("loop")) loop_table(levels, threads, std::min(repeats, 3), limits);
  if (wanted("phases"))
    phases_table(std::max(sierpinski_ran, 1), std::min(levels, 7), 1, std::min(repeats, 3), limits);
  if (wanted("edit")) edit_table(bench::parse_sizes(edit_sizes), 51);
  if (wanted("springs")) springs_table(bench::parse_sizes(edit_sizes), 51);
  if (wanted("match")) match_after_edit_table(bench::parse_sizes(edit_sizes), 7);

  return 0;
}
