#include "cli/common.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <ostream>

namespace topocoll::cli {

CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description) {
  CLI::App* command = parent.add_subcommand(name, description);
  command->allow_extras();
  command->footer("Exit status: 0 success, 1 wrong arguments or a failed run (see 'topocoll --help').");
  return command;
}

CLI::Validator at_least(std::int64_t minimum) {
  const std::string bound = ">= " + std::to_string(minimum);
  return CLI::Validator(
      [minimum, bound](std::string& text) {
        std::int64_t value = 0;
        if (CLI::detail::lexical_cast(text, value) && value >= minimum) return std::string();
        return "must be an integer " + bound + ", not '" + text + "'";
      },
      bound);
}

namespace {

CLI::Validator finite_number(bool zero_allowed) {
  const std::string bound = zero_allowed ? ">= 0" : "> 0";
  return CLI::Validator(
      [zero_allowed, bound](std::string& text) {
        double value = 0;
        if (CLI::detail::lexical_cast(text, value) && std::isfinite(value) &&
            (value > 0 || (zero_allowed && value == 0)))
          return std::string();
        return "must be a finite number " + bound + ", not '" + text + "'";
      },
      bound);
}

}  // namespace

CLI::Validator positive() {
  return finite_number(false);
}
CLI::Validator non_negative() {
  return finite_number(true);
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

ProgressLine::ProgressLine() : on_(isatty(STDERR_FILENO) != 0) {}

void ProgressLine::show(const std::string& what, std::int64_t steps) {
  if (!on_) return;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(steps) / seconds : 0.0;
  std::fprintf(stderr, "\r%s, step %lld, %.0f steps/s   ", what.c_str(), static_cast<long long>(steps), rate);
  std::fflush(stderr);
}

ProgressLine::~ProgressLine() {
  if (on_) std::fputc('\n', stderr);
}

namespace {
std::string python_of_this_environment() {
  if (const char* chosen = std::getenv("TOPOCOLL_PYTHON"); chosen && *chosen) return chosen;
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error && std::filesystem::exists(self.parent_path() / "python3", error))
    return (self.parent_path() / "python3").string();
  return "python3";
}
}  // namespace

int run_python_subcommand(const std::string& subcommand, const std::vector<std::string>& args,
                          const std::string& install) {
  std::vector<std::string> all{python_of_this_environment(), "-m", "topocoll", subcommand};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : all) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::cout.flush();
  execvp(argv[0], argv.data());
  std::cerr << "topocoll " << subcommand << ": error: cannot run " << all[0] << " (" << std::strerror(errno)
            << "): " << install << "\n";
  return failure;
}

}  // namespace topocoll::cli
