// OBJ and OFF polygon meshes read into complexes; malformed files name the line.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "topocoll/complex/complex.hpp"
#include "topocoll/io/mesh_text.hpp"

using namespace topocoll;
namespace fs = std::filesystem;

namespace {

fs::path written(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "topocoll_mesh_text";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string error_of(const fs::path& p) {
  try {
    (void)read_mesh_text(p);
  } catch (const IoError& e) {
    return e.what();
  }
  FAIL("no error for " << p);
  return {};
}

// A cube's surface: 8 corners, 6 quads; the OBJ also has a point no face uses,
// texture coordinates, normals and v/vt/vn face corners.
const char* cube_obj = R"(# a cube
o cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
v 5 5 5
vt 0 0
vn 0 0 1
f 1/1/1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2//1 3 7 6
f 3 4 8 7
f -6 -9 -5 -2
)";

}  // namespace

TEST_CASE("an OBJ and an OFF cube read into the same closed surface") {
  const Complex obj = read_mesh_text(written("cube.obj", cube_obj));
  CHECK(obj.is_valid());
  CHECK(obj.dimension() == 2);
  CHECK(obj.count(0) == 8);  // the unused point is dropped
  CHECK(obj.count(1) == 12);
  CHECK(obj.count(2) == 6);
  CHECK(obj.betti() == std::vector<CellId>{1, 0, 1});
  const Complex off =
      read_mesh_text(written("cube.off",
                             "OFF\n8 6 12\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                             "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n"));
  CHECK(off.is_valid());
  CHECK(off.betti() == std::vector<CellId>{1, 0, 1});
  CHECK(off.count(1) == 12);
  CHECK(is_mesh_text("A.OBJ"));
  CHECK(!is_mesh_text("a.vtu"));
}

TEST_CASE("malformed mesh files are IoErrors that name the file and the line") {
  CHECK_THAT(error_of(written("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")),
             Catch::Contains("bad_index.obj:4:") && Catch::Contains("names vertex 4"));
  CHECK_THAT(error_of(written("nan.obj", "v 0 nan 0\n")),
             Catch::Contains("nan.obj:1:") && Catch::Contains("not finite"));
  CHECK_THAT(error_of(written("word.obj", "v 0 x 0\n")), Catch::Contains("'x' is not a number"));
  CHECK_THAT(error_of(written("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n")),
             Catch::Contains("2 corners (at least 3)"));
  CHECK_THAT(error_of(written("empty.obj", "# nothing\n")), Catch::Contains("no faces"));
  CHECK_THAT(error_of(written("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n")),
             Catch::Contains("short.off") && Catch::Contains("ends after 2 of 3 vertices"));
  CHECK_THAT(error_of(written("huge.off", "OFF\n99999999999 1 0\n")), Catch::Contains("out of range"));
  CHECK_THAT(error_of(written("noheader.off", "3 1 0\n")), Catch::Contains("starts with OFF"));
  CHECK_THAT(error_of(written("fan.obj",
                              "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\n"
                              "f 1 2 3\nf 1 2 4\nf 1 2 5\n")),  // three triangles on one edge
             Catch::Contains("not describe a valid surface"));
  CHECK_THAT(error_of("missing.obj"), Catch::Contains("cannot open"));
  CHECK_THAT(error_of("mesh.vtu"), Catch::Contains("through Python"));
}
