#pragma once
// Bench helpers: run a measurement in a child process (so that each one has its own
// peak memory), repeat it, and report medians.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace bench {

struct Sample {
  double seconds = 0;
  double peak_bytes = 0;  // peak resident memory above the child's start
};

inline double resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
}

/// Runs `work` in a forked child; `work` returns the seconds it measured itself.
inline Sample in_child(const std::function<double()>& work) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const double before = resident_bytes();
    Sample s;
    s.seconds = work();
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    s.peak_bytes = static_cast<double>(u.ru_maxrss) * 1024.0 - before;
    if (write(fds[1], &s, sizeof s) != sizeof s) _exit(2);
    _exit(0);
  }
  close(fds[1]);
  Sample s;
  const auto got = read(fds[0], &s, sizeof s);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof s || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("the measurement failed");
  return s;
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Median seconds and median peak bytes of `repeats` child runs.
inline Sample median_of(int repeats, const std::function<double()>& work) {
  std::vector<double> t, m;
  for (int r = 0; r < repeats; ++r) {
    const Sample s = in_child(work);
    t.push_back(s.seconds);
    m.push_back(s.peak_bytes);
  }
  return {median(t), median(m)};
}

/// "20x2,100x10" as (nx, ny) pairs.
inline std::vector<std::pair<std::int64_t, std::int64_t>> parse_sizes(const std::string& text) {
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto x = item.find('x');
    out.emplace_back(std::stoll(item.substr(0, x)), std::stoll(item.substr(x + 1)));
  }
  return out;
}

/// "1,2" as integers.
inline std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::stoi(item));
  return out;
}

template <class F>
double seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace bench
