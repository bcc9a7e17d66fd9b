#include <hdf5.h>
#include <catch2/catch.hpp>

#include "io/hdf5_file.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>

#include "check_complex.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/io/state.hpp"

using namespace topocoll;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir()
      : path(fs::temp_directory_path() /
             ("topocoll-test-" + std::to_string(::getpid()) + "-" + std::to_string(rand()))) {
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  fs::path operator/(const std::string& name) const { return path / name; }
};

void decorate(Complex& c) {
  Values& v = c.values();
  const Symbol token = v.symbols().intern("token"), cell = v.symbols().intern("cell");
  const int D = c.dimension();
  v.table(D).add("value", FieldType::symbol(), false);
  for (CellId i = 0; i < c.count(D); ++i) v.set(D, i, "value", i == 0 ? token : cell);
  v.table(0).add("m", FieldType::float64());
  v.table(0).add("tag", FieldType::int64(), false);
  v.table(0).add("fixed", FieldType::boolean());
  v.table(0).add("v", FieldType::vector(3));
  v.table(1).add("end", FieldType::cell(0));
  for (CellId i = 0; i < c.count(0); ++i) {
    v.set(0, i, "m", 1.0 / double(i + 1));
    if (i % 3 == 0) v.set(0, i, "tag", std::int64_t{i * 7});
    v.set(0, i, "fixed", i % 2 == 0);
    v.set(0, i, "v", std::vector<double>{double(i), -double(i), 0.5});
  }
  for (CellId e = 0; e < c.count(1); ++e) v.set(1, e, "end", CellRef{0, c.faces(1, e)[1]});
  v.set_policy(0, "m", {MergeRule::sum, SplitRule::divide});
  v.record_types().declare({"Vertex", {{"px", FieldType::float64()}, {"m", FieldType::float64()}}});
}

void require_same(const Complex& a, const Complex& b) {
  REQUIRE(b.is_valid());
  REQUIRE(a.dimension() == b.dimension());
  REQUIRE(a.embedding_dimension() == b.embedding_dimension());
  REQUIRE(a.counts() == b.counts());
  auto va = a.view(), vb = b.view();
  for (int d = 1; d <= a.dimension(); ++d) {
    INFO("faces of dimension " << d);
    REQUIRE(va->faces(d) == vb->faces(d));
  }
  if (a.dimension() >= 2) {
    REQUIRE(va->loops() == vb->loops());
    REQUIRE(std::vector<std::int8_t>(va->top_orientation().begin(), va->top_orientation().end()) ==
            std::vector<std::int8_t>(vb->top_orientation().begin(), vb->top_orientation().end()));
  }
  REQUIRE(a.values().symbols().names() == b.values().symbols().names());
  REQUIRE(a.values().record_types().all().size() == b.values().record_types().all().size());
  for (int d = 0; d <= a.dimension(); ++d) {
    const FieldTable& ta = a.fields(d);
    const FieldTable& tb = b.fields(d);
    REQUIRE(ta.names() == tb.names());
    for (const auto& ca : ta.columns()) {
      INFO("field " << ca->name() << " of dimension " << d);
      const Column& cb = tb.get(ca->name());
      REQUIRE(ca->type() == cb.type());
      REQUIRE(std::memcmp(ca->bytes(), cb.bytes(), ca->rows() * ca->type().row_size()) == 0);
      for (std::size_t r = 0; r < ca->rows(); ++r) REQUIRE(ca->present(r) == cb.present(r));
      REQUIRE(a.values().policy(d, *ca).merge == b.values().policy(d, cb).merge);
      REQUIRE(a.values().policy(d, *ca).split == b.values().policy(d, cb).split);
    }
  }
}

/// Runs `edit` on the file with the raw HDF5 API (to break it on purpose).
template <class F>
void edit_file(const fs::path& p, F edit) {
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  edit(f);
  H5Fclose(f);
}

}  // namespace

TEST_CASE("save and load are lossless") {
  TempDir dir;
  std::vector<Complex> cases;
  cases.push_back(sheet(3, 2));
  cases.push_back(closed_ring_of_cubes(5, 2));
  cases.push_back(ring(7));
  cases.push_back(grid(2, 3));
  cases.push_back(line(6));
  Complex sewn = sheet(4, 1);
  sewn.sew(0, 4 * 5, 0, 16);
  cases.push_back(std::move(sewn));
  for (Complex& c : cases) {
    decorate(c);
    const fs::path p = dir / "state.h5";
    save(c, p);
    REQUIRE(fs::exists(p));
    Complex back = load(p);
    require_same(c, back);
    // A second round trip writes the same file contents.
    save(back, dir / "again.h5");
    require_same(c, load(dir / "again.h5"));
  }
}

TEST_CASE("loading a missing, foreign or malformed file names the problem") {
  TempDir dir;
  CHECK_THROWS_AS(load(dir / "none.h5"), IoError);
  CHECK_THROWS_WITH(load(dir / "none.h5"), Catch::Contains("no such file"));
  {
    std::ofstream text(dir / "text.h5");
    text << "not an HDF5 file\n";
  }
  CHECK_THROWS_WITH(load(dir / "text.h5"), Catch::Contains("not an HDF5 file"));

  Complex c = sheet(2, 2);
  decorate(c);
  const fs::path good = dir / "good.h5";
  save(c, good);
  auto broken_copy = [&](const std::string& name, auto edit) {
    const fs::path p = dir / name;
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    edit_file(p, edit);
    return p;
  };
  const fs::path foreign = broken_copy("foreign.h5", [](hid_t f) { H5Adelete(f, "format"); });
  CHECK_THROWS_WITH(load(foreign), Catch::Contains("format"));
  const fs::path newer = broken_copy("newer.h5", [](hid_t f) {
    const std::int64_t v = 3;
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT64, &v);
    H5Aclose(a);
  });
  CHECK_THROWS_WITH(load(newer), Catch::Contains("format_version 3"));
  const fs::path missing =
      broken_copy("missing.h5", [](hid_t f) { H5Ldelete(f, "/cells/2/faces", H5P_DEFAULT); });
  CHECK_THROWS_WITH(load(missing), Catch::Contains("/cells/2/faces") && Catch::Contains("missing"));
  const fs::path wrong_type = broken_copy("wrong_type.h5", [](hid_t f) {
    H5Ldelete(f, "/cells/3/faces", H5P_DEFAULT);
    hsize_t n = 3;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t set = H5Dcreate2(f, "/cells/3/faces", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(set);
    H5Sclose(space);
  });
  CHECK_THROWS_WITH(load(wrong_type), Catch::Contains("/cells/3/faces") && Catch::Contains("element type"));
  const fs::path out_of_range = broken_copy("range.h5", [](hid_t f) {
    hid_t set = H5Dopen2(f, "/cells/1/faces", H5P_DEFAULT);
    const std::int64_t big = 1000;
    hsize_t at = 0, one = 1;
    hid_t file_space = H5Dget_space(set);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &at, nullptr, &one, nullptr);
    hid_t mem = H5Screate_simple(1, &one, nullptr);
    H5Dwrite(set, H5T_NATIVE_INT64, mem, file_space, H5P_DEFAULT, &big);
    H5Sclose(mem);
    H5Sclose(file_space);
    H5Dclose(set);
  });
  CHECK_THROWS_WITH(load(out_of_range), Catch::Contains("/cells/1/faces") && Catch::Contains("out of range"));
  const fs::path bad_field =
      broken_copy("field.h5", [](hid_t f) { H5Adelete_by_name(f, "/fields/0/m", "type", H5P_DEFAULT); });
  CHECK_THROWS_WITH(load(bad_field), Catch::Contains("/fields/0/m"));
  const fs::path short_field = broken_copy("short.h5", [](hid_t f) {
    H5Ldelete(f, "/fields/0/tag", H5P_DEFAULT);
    hsize_t n = 3;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t set = H5Dcreate2(f, "/fields/0/tag", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t ts = H5Screate(H5S_SCALAR);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 5);
    hid_t a = H5Acreate2(set, "type", t, ts, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, "int64");
    H5Aclose(a);
    H5Tclose(t);
    H5Sclose(ts);
    H5Dclose(set);
    H5Sclose(space);
  });
  CHECK_THROWS_WITH(load(short_field), Catch::Contains("/fields/0/tag") && Catch::Contains("shape"));
  // A truncated file.
  const fs::path truncated = dir / "truncated.h5";
  fs::copy_file(good, truncated);
  fs::resize_file(truncated, fs::file_size(good) / 2);
  CHECK_THROWS_AS(load(truncated), IoError);
}

TEST_CASE("saving is atomic and reports unwritable places") {
  TempDir dir;
  Complex c = sheet(2, 1);
  CHECK_THROWS_AS(save(c, dir / "no" / "such" / "dir" / "x.h5"), IoError);
  // A directory in the way: the rename fails, the old contents stay, no temporary is left.
  fs::create_directories(dir / "taken.h5" / "inside");
  CHECK_THROWS_AS(save(c, dir / "taken.h5"), IoError);
  REQUIRE(fs::exists(dir / "taken.h5" / "inside"));
  std::size_t entries = 0;
  for (auto& e : fs::directory_iterator(dir.path)) {
    (void)e;
    ++entries;
  }
  REQUIRE(entries == 1);
  // Overwriting replaces the file whole.
  save(sheet(1, 1), dir / "state.h5");
  save(c, dir / "state.h5");
  REQUIRE(load(dir / "state.h5").counts() == c.counts());
}

namespace {

/// Replaces a string attribute by a variable-length one (what format version 1 wrote).
void variable_length_attribute(hid_t object, const char* name, const char* value) {
  H5Adelete(object, name);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(object, name, t, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, &value);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(t);
}

void set_version(hid_t f, std::int64_t v) {
  hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &v);
  H5Aclose(a);
}

}  // namespace

TEST_CASE("strings are fixed-length; variable-length ones are read from version 1 files only") {
  TempDir dir;
  Complex c = sheet(2, 1);
  decorate(c);
  const fs::path p = dir / "s.h5";
  save(c, p);
  {
    io::QuietErrors quiet;
    const io::File f = io::File::open(p, "s.h5");
    CHECK(f.attribute_i64("/", "format_version") == 2);
  }
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t a = H5Aopen(f, "format", H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  CHECK(H5Tis_variable_str(t) == 0);
  H5Tclose(t);
  H5Aclose(a);
  hid_t s = H5Dopen2(f, "/symbols", H5P_DEFAULT);
  t = H5Dget_type(s);
  CHECK(H5Tis_variable_str(t) == 0);
  H5Tclose(t);
  H5Dclose(s);
  H5Fclose(f);

  // A version 1 file (variable-length strings) still loads, the same complex.
  const fs::path v1 = dir / "v1.h5";
  fs::copy_file(p, v1);
  edit_file(v1, [](hid_t file) {
    set_version(file, 1);
    variable_length_attribute(file, "format", "topocoll");
  });
  require_same(c, load(v1));

  // In a version 2 file a variable-length string is refused before it is read.
  const fs::path v2 = dir / "v2.h5";
  fs::copy_file(p, v2);
  edit_file(v2, [](hid_t file) { variable_length_attribute(file, "format", "topocoll"); });
  CHECK_THROWS_WITH(load(v2), Catch::Contains("variable-length strings are not read"));
}
