// The topocoll command line: `topocoll demo`, `topocoll info FILE`,
// `topocoll build KIND ARGS --out FILE`.
#include <topocoll/topocoll.hpp>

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
    "  topocoll demo [--out DIR]            build the flagship sheet and its tube, write them to DIR (out/)\n"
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

int demo(const Args& a) {
  const fs::path out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out");
  fs::create_directories(out);
  const auto t0 = std::chrono::steady_clock::now();
  Complex s = sheet(20, 2);
  std::cout << "sheet 20x2:\n";
  describe(s, std::cout);
  Complex tube = closed_ring_of_cubes(20, 2);
  std::cout << "the sheet closed into a tube (closed_ring_of_cubes 20x2):\n";
  describe(tube, std::cout);
  save(s, out / "sheet.h5");
  save(tube, out / "tube.h5");
  {
    TimeSeriesWriter series(out / "series.h5");
    series.write(s, 0.0);
    series.write(tube, 1.0);
    series.close();
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "wrote (in " << ms << " ms):\n"
            << "  " << fs::absolute(out / "sheet.h5").string() << "\n"
            << "  " << fs::absolute(out / "tube.h5").string() << "\n"
            << "  " << fs::absolute(out / "series.xdmf").string() << "  (open in ParaView)\n";
  return 0;
}

int build(const Args& a) {
  if (a.positional.empty() || !a.options.count("out")) throw ValueError("build needs a kind and --out FILE");
  const std::string kind = a.positional[0];
  const double size = a.options.count("a") ? real(a.options.at("a"), "--a") : 1.0;
  auto need = [&](std::size_t n) {
    if (a.positional.size() != n + 1) throw ValueError("build " + kind + " takes " + std::to_string(n) + " sizes");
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
