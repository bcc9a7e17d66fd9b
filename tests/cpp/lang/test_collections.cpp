// The toplevel's collections: seqs (built with the comma, seq:() and iota,
// printed in order, rewritten left to right by <0,1> rules) and loaded meshes.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/lang/program.hpp"
#include "topocoll/lang/run.hpp"

using namespace topocoll;
using namespace topocoll::lang;

namespace {

/// What the program prints, run on `threads` threads.
std::string printed(const std::string& text, int threads = 2) {
  std::string out;
  RunOptions o;
  o.print = [&](std::string_view s) { out += s; };
  o.threads = threads;
  const Program p = compile(text, "seq.mgs");
  Runner r(p, o);
  r.run();
  return out;
}

std::string run_error(const std::string& text) {
  try {
    (void)printed(text);
  } catch (const SyntaxError& e) {
    return e.what();
  }
  FAIL("no error for: " << text);
  return {};
}

}  // namespace

TEST_CASE("seqs are built with the comma, seq:(), ():seq and iota, and print in order") {
  CHECK(printed("print(3, 1, 2, seq:());;") == "3 1 2 seq:()\n");  // a call's commas separate arguments
  CHECK(printed("s := 3, 1, 2, seq:();;\nprint(s);;") == "3, 1, 2, seq:()\n");
  CHECK(printed("s := 1.5, 2, ():seq;;\nprint(s);;") == "1.5, 2, seq:()\n");
  CHECK(printed("s := `b, `a, seq:();;\nprint(s);;") == "`b, `a, seq:()\n");
  CHECK(printed("s := iota(4, seq:());;\nt := 9, s;;\nprint(t, size(t, 0), size(t, 1));;") ==
        "9, 0, 1, 2, 3, seq:() 5 4\n");
  CHECK(printed("print(seq:(), size(seq:(), 0));;") == "seq:() 0\n");
}

TEST_CASE("rules on a seq match left to right: bubble sort, on any number of threads") {
  const std::string sort =
      "trans sort = { x, y / x > y => y, x };;\n"
      "s := 4, 9, 2, 7, 1, 8, 3, 10, 6, 5, seq:();;\n"
      "print(sort(s));;\nprint(sort[*](s));;";
  const std::string expected =
      "4, 2, 9, 1, 7, 3, 8, 6, 10, 5, seq:()\n"  // one maximal-parallel step
      "1, 2, 3, 4, 5, 6, 7, 8, 9, 10, seq:()\n";
  CHECK(printed(sort, 1) == expected);
  CHECK(printed(sort, 2) == expected);
  // Reversed: the order of the pattern is the seq's, not the line's two directions.
  CHECK(printed("trans rev = { x, y / x < y => y, x };;\nprint(rev[*](iota(5, seq:())));;") ==
        "4, 3, 2, 1, 0, seq:()\n");
  // Symbols: the rule moves `a to the front.
  CHECK(printed("trans front = { x, `a => `a, x };;\nprint(front[*]((`b, `c, `a, seq:())));;") ==
        "`a, `b, `c, seq:()\n");
}

TEST_CASE("malformed seqs are errors at their place") {
  CHECK_THAT(run_error("u := 1, true, seq:();;"),
             Catch::Contains("seq.mgs:1:9") && Catch::Contains("the elements of a seq are of one kind"));
  CHECK_THAT(run_error("u := 1, 2, 3;;"), Catch::Contains("ends with a seq") && Catch::Contains("an int"));
  CHECK_THAT(run_error("u := 1, line(3);;"), Catch::Contains("a collection that is not a seq"));
  CHECK_THAT(run_error("u := \"a\", seq:();;"), Catch::Contains("a seq holds numbers, bools or symbols"));
  CHECK_THAT(run_error("trans t = { x+, y => x, y };;\nu := t((1, 2, seq:()));;"),
             Catch::Contains("repeated elements (x+, x*) are not supported on seqs"));
  CHECK_THAT(run_error("u := iota(-1, seq:());;"), Catch::Contains("n from 0 to 10^8"));
}

TEST_CASE("a seq's vertices keep their place: a swap moves values, not positions") {
  RunOptions o;
  o.print = [](std::string_view) {};
  const Program p =
      compile("trans sort = { x, y / x > y => y, x };;\ns := sort[*]((3, 1, 2, seq:()));;", "seq.mgs");
  Runner r(p, o);
  r.run();
  const Complex& s = r.collection("s");
  CHECK(s.is_valid());
  CHECK(s.count(0) == 3);
  CHECK(s.count(1) == 2);
  for (CellId v = 0; v < 3; ++v) {
    CHECK(s.values().get(0, v, "value") == Value{std::int64_t{v + 1}});
    CHECK(s.values().get(0, v, "px") == Value{static_cast<double>(v)});
  }
}

TEST_CASE("load reads .obj and .off meshes; other formats need the Python reader") {
  const auto dir = std::filesystem::temp_directory_path() / "topocoll_mgs_load";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
  std::ofstream(dir / "tri.vtu") << "<VTKFile/>\n";
  const std::string obj = (dir / "tri.obj").string(), vtu = (dir / "tri.vtu").string();
  CHECK(printed("m := load(\"" + obj + "\");;\nprint(size(m, 0), size(m, 1), size(m, 2), betti(m, 0));;") ==
        "4 5 2 1\n");
  CHECK_THAT(run_error("m := load(\"" + vtu + "\");;"),
             Catch::Contains("seq.mgs:1:11") &&
                 Catch::Contains("'.vtu' files load when the program runs from Python"));
  // With a reader for them (what Python passes), they load through it.
  RunOptions o;
  o.print = [](std::string_view) {};
  std::string asked;
  o.load_mesh = [&](const std::string& path) {
    asked = path;
    return line(3);
  };
  const Program p = compile("m := load(\"" + vtu + "\");;", "seq.mgs");
  Runner r(p, o);
  r.run();
  CHECK(asked == vtu);
  CHECK(r.collection("m").count(0) == 3);
}
