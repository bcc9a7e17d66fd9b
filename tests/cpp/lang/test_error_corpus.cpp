// The corpus of malformed MGS programs in lang/errors: each file must fail with its
// expected message at its expected place, when compiled or, for the `run` lines,
// when run. expected.txt lists `file<TAB>check|run<TAB>LINE:COL<TAB>substring`.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "topocoll/lang/program.hpp"
#include "topocoll/lang/run.hpp"

#ifndef TOPOCOLL_ERROR_CORPUS
#error \
    "TOPOCOLL_ERROR_CORPUS must hold the absolute path of tests/cpp/lang/errors (see tests/cpp/CMakeLists.txt)"
#endif

using namespace topocoll::lang;
namespace fs = std::filesystem;

namespace {

const fs::path corpus{TOPOCOLL_ERROR_CORPUS};

struct Case {
  std::string file;
  bool run = false;  ///< the program compiles; the error comes when it runs
  int line = 0, column = 0;
  std::string message;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) FAIL("cannot read " << path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t from = 0;
  for (std::size_t tab; (tab = line.find('\t', from)) != std::string::npos; from = tab + 1)
    fields.push_back(line.substr(from, tab - from));
  fields.push_back(line.substr(from));
  return fields;
}

std::vector<Case> read_cases() {
  std::istringstream in(read_text(corpus / "expected.txt"));
  std::vector<Case> cases;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    INFO("expected.txt, line " << number << ": " << line);
    const auto fields = split_tabs(line);
    REQUIRE(fields.size() == 4);
    REQUIRE((fields[1] == "check" || fields[1] == "run"));
    Case c;
    c.file = fields[0];
    c.run = fields[1] == "run";
    const std::size_t colon = fields[2].find(':');
    REQUIRE(colon != std::string::npos);
    c.line = std::stoi(fields[2].substr(0, colon));
    c.column = std::stoi(fields[2].substr(colon + 1));
    c.message = fields[3];
    // An empty substring would accept any message.
    REQUIRE(!c.message.empty());
    cases.push_back(std::move(c));
  }
  return cases;
}

/// The SyntaxError the case ends with; fails the test on any other outcome, so that
/// a crash turned exception or a message without a place cannot pass unnoticed.
SyntaxError error_of(const Case& c) {
  const std::string text = read_text(corpus / c.file);
  std::optional<Program> program;
  try {
    program.emplace(compile(text, c.file));
  } catch (const SyntaxError& e) {
    // A `run` case that fails to compile tests the checker, not the runner.
    if (c.run) FAIL("expected to compile and fail when run, but compiling failed:\n" << e.what());
    return e;
  } catch (const std::exception& e) {
    FAIL("compiling threw something other than a SyntaxError: " << e.what());
  }
  if (!c.run) FAIL("compiled without an error");
  RunOptions options;
  options.print = [](std::string_view) {};
  try {
    Runner(*program, options).run();
  } catch (const SyntaxError& e) {
    return e;
  } catch (const std::exception& e) {
    FAIL("running threw something other than a SyntaxError: " << e.what());
  }
  FAIL("ran without an error");
  throw;  // not reached: FAIL throws
}

/// Read once: every section of the test below runs the test case again from the top.
const std::vector<Case>& all_cases() {
  static const std::vector<Case> cases = read_cases();
  return cases;
}

}  // namespace

TEST_CASE("the error corpus lists every program it holds, and enough of them") {
  std::set<std::string> listed;
  for (const Case& c : all_cases()) {
    INFO(c.file);
    REQUIRE(listed.insert(c.file).second);
    REQUIRE(fs::is_regular_file(corpus / c.file));
  }
  // A program without an expectation would never be checked.
  for (const auto& entry : fs::directory_iterator(corpus))
    if (entry.path().extension() == ".mgs") {
      INFO(entry.path().filename().string() << " has no line in expected.txt");
      REQUIRE(listed.contains(entry.path().filename().string()));
    }
  REQUIRE(listed.size() >= 60);
}

TEST_CASE("each malformed program fails with its message at its place") {
  for (const Case& c : all_cases()) {
    // One section per program, so that a failure names it and the others still run.
    DYNAMIC_SECTION(c.file) {
      const SyntaxError e = error_of(c);
      INFO(e.what());
      REQUIRE(e.file() == c.file);
      REQUIRE(e.line() == c.line);
      REQUIRE(e.column() == c.column);
      REQUIRE_THAT(e.message(), Catch::Contains(c.message));
    }
  }
}
