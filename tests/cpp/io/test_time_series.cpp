#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "io/hdf5_file.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/io/time_series.hpp"

using namespace topocoll;
namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path path;
  TempDir()
      : path(fs::temp_directory_path() /
             ("topocoll-ts-" + std::to_string(::getpid()) + "-" + std::to_string(rand()))) {
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}
}  // namespace

TEST_CASE("a series of frames across a topology change") {
  TempDir dir;
  const fs::path path = dir.path / "run.h5";
  Complex s = sheet(6, 2);
  s.fields(0).add("speed", FieldType::float64());
  {
    TimeSeriesWriter series(path);
    for (int n = 0; n < 3; ++n) {
      s.field(0, "speed").values<double>()[0] = n;
      series.write(s, 0.5 * n);
    }
    REQUIRE(!fs::exists(path));  // under a temporary name until closed
    std::vector<SewPair> pairs;
    for (CellId j = 0; j < 2; ++j) pairs.push_back({j, 6 * 9 + j, 2 * j, (6 * 3 + j) * 2});
    s.sew(pairs);
    series.write(s, 1.5);
    series.write(s, 2.0);
    REQUIRE(series.frames() == 5);
    REQUIRE(series.topologies() == 2);
    CHECK_THROWS_AS(series.write(s, 1.0), ValueError);  // time goes backwards
    series.close();
  }
  REQUIRE(fs::exists(path));
  const std::string xdmf = read_text(dir.path / "run.xdmf");
  REQUIRE(count(xdmf, "<Grid Name=\"frame_") == 5);
  REQUIRE(count(xdmf, "TopologyType=\"Hexahedron\" NumberOfElements=\"12\"") == 5);
  REQUIRE(count(xdmf, "run.h5:/topologies/1/connectivity") == 2);
  REQUIRE(count(xdmf, "Name=\"speed\"") == 5);

  io::QuietErrors quiet;
  const io::File f = io::File::open(path, path.string());
  std::vector<hsize_t> dims;
  auto conn = f.read_i64("/topologies/0/connectivity", dims);
  REQUIRE(dims == std::vector<hsize_t>{12, 8});
  auto points = f.read_f64("/frames/0/points", dims);
  REQUIRE(dims == std::vector<hsize_t>{42, 3});
  // VTK order: the bottom quad turns so that its normal points to the top.
  for (std::size_t c = 0; c < 12; ++c) {
    auto p = [&](int i) {
      const auto v = static_cast<std::size_t>(conn[8 * c + static_cast<std::size_t>(i)]);
      return std::array<double, 3>{points[3 * v], points[3 * v + 1], points[3 * v + 2]};
    };
    auto a = p(0), b = p(1), d = p(3), t = p(4);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    REQUIRE(n[0] * (t[0] - a[0]) + n[1] * (t[1] - a[1]) + n[2] * (t[2] - a[2]) == Approx(1.0));
  }
  REQUIRE(f.read_f64("/frames/2/fields/0/speed", dims)[0] == 2.0);
  REQUIRE(f.attribute_f64("/frames/3", "time") == 1.5);
  REQUIRE(f.attribute_i64("/frames/3", "topology") == 1);
}

TEST_CASE("2D and 1D series, and a failed series leaves no file") {
  TempDir dir;
  {
    TimeSeriesWriter series(dir.path / "ring.h5");
    series.write(ring(8), 0.0);
  }  // closed by the destructor
  REQUIRE(count(read_text(dir.path / "ring.xdmf"), "TopologyType=\"Quadrilateral\" NumberOfElements=\"8\"") ==
          1);
  {
    TimeSeriesWriter series(dir.path / "line.h5");
    series.write(line(4), 0.0);
    series.close();
  }
  REQUIRE(count(read_text(dir.path / "line.xdmf"), "Polyline") == 1);
  {
    TimeSeriesOptions options;
    options.fields = {{0, "nope"}};
    TimeSeriesWriter series(dir.path / "failed.h5", options);
    CHECK_THROWS_AS(series.write(grid(2, 2), 0.0), KeyError);
  }
  REQUIRE(!fs::exists(dir.path / "failed.h5"));
  REQUIRE(!fs::exists(dir.path / "failed.xdmf"));
  std::size_t entries = 0;
  for (auto& e : fs::directory_iterator(dir.path)) {
    (void)e;
    ++entries;
  }
  REQUIRE(entries == 4);  // ring.h5, ring.xdmf, line.h5, line.xdmf
}

TEST_CASE("vertex vectors are also written as Vector attributes") {
  TempDir dir;
  Complex s = sheet(2, 1);
  for (const char* c : {"vx", "vy", "vz", "ax", "ay"}) s.fields(0).add(c, FieldType::float64());
  for (CellId v = 0; v < s.count(0); ++v) {
    s.values().set(0, v, "vx", 1.0 * v);
    s.values().set(0, v, "vy", 2.0 * v);
    s.values().set(0, v, "vz", 3.0 * v);
  }
  {
    TimeSeriesWriter series(dir.path / "v.h5");
    series.write(s, 0.0);
    series.close();
  }
  const std::string xdmf = read_text(dir.path / "v.xdmf");
  CHECK(count(xdmf, "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">") == 1);
  CHECK(count(xdmf, "v.h5:/frames/0/vectors/velocity") == 1);
  CHECK(count(xdmf, "acceleration") == 0);  // az is missing: no vector
  io::QuietErrors quiet;
  const io::File f = io::File::open(dir.path / "v.h5", "v.h5");
  std::vector<hsize_t> dims;
  const auto v = f.read_f64("/frames/0/vectors/velocity", dims);
  REQUIRE(dims == std::vector<hsize_t>{static_cast<hsize_t>(s.count(0)), 3});
  for (std::size_t k = 0; k < static_cast<std::size_t>(s.count(0)); ++k) {
    CHECK(v[3 * k] == 1.0 * static_cast<double>(k));
    CHECK(v[3 * k + 1] == 2.0 * static_cast<double>(k));
    CHECK(v[3 * k + 2] == 3.0 * static_cast<double>(k));
  }
}

namespace {
/// What the file under the final name holds: its frame count and status.
struct Published {
  std::size_t frames = 0;
  std::string status;
};

Published published(const fs::path& path) {
  io::QuietErrors quiet;
  const io::File f = io::File::open(path, path.string());
  return {f.members("/frames").size(), f.attribute_string("/", "status")};
}

std::size_t files_in(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

/// Writes frame n of a deterministic run: a sheet whose vertices move with n.
void write_frame(TimeSeriesWriter& series, Complex& s, int n) {
  auto px = s.field(0, "px").values<double>();
  for (std::size_t v = 0; v < px.size(); ++v) px[v] += 0.01 * n;
  series.write(s, n);
}
}  // namespace

TEST_CASE("flushes publish whole series under the final name while the run goes on") {
  TempDir dir;
  const fs::path path = dir.path / "run.h5";
  Complex s = sheet(3, 1);
  TimeSeriesOptions options;
  options.flush_seconds = 0;  // every frame
  TimeSeriesWriter series(path, options);
  for (int n = 0; n < 4; ++n) {
    write_frame(series, s, n);
    REQUIRE(series.flushed_frames() == static_cast<std::size_t>(n + 1));
    const Published p = published(path);
    REQUIRE(p.frames == static_cast<std::size_t>(n + 1));
    REQUIRE(p.status == "running");
    REQUIRE(count(read_text(dir.path / "run.xdmf"), "<Grid Name=\"frame_") ==
            static_cast<std::size_t>(n + 1));
    REQUIRE(files_in(dir.path) == 3);  // run.h5, run.xdmf and the working copy
  }
  std::vector<SewPair> pairs{{0, 3 * 3, 0, 3 * 2}};
  s.sew(pairs);  // a new topology, copied into the working copy at the next flush
  write_frame(series, s, 4);
  write_frame(series, s, 5);
  series.close();
  const Published p = published(path);
  REQUIRE(p.frames == 6);
  REQUIRE(p.status == "complete");
  REQUIRE(files_in(dir.path) == 2);
  io::QuietErrors quiet;
  const io::File f = io::File::open(path, path.string());
  REQUIRE(f.members("/topologies").size() == 2);
  std::vector<hsize_t> dims;
  REQUIRE(f.read_f64("/frames/5/points", dims)[0] == s.field(0, "px").values<double>()[0]);
  REQUIRE(f.attribute_i64("/frames/5", "topology") == 1);
}

TEST_CASE("flush_seconds: at close only, on demand, and checked") {
  TempDir dir;
  const fs::path path = dir.path / "run.h5";
  Complex s = sheet(2, 1);
  TimeSeriesOptions options;
  options.flush_seconds = std::numeric_limits<double>::infinity();
  TimeSeriesWriter series(path, options);
  write_frame(series, s, 0);
  write_frame(series, s, 1);
  REQUIRE(!fs::exists(path));
  series.flush();
  REQUIRE(published(path).frames == 2);
  write_frame(series, s, 2);
  REQUIRE(published(path).frames == 2);
  series.close();
  REQUIRE(published(path).frames == 3);
  options.flush_seconds = -1;
  REQUIRE_THROWS_AS(TimeSeriesWriter(dir.path / "bad.h5", options), ValueError);
}

TEST_CASE("a run killed after a flush leaves every frame flushed, readable") {
  TempDir dir;
  const fs::path path = dir.path / "killed.h5";
  constexpr int written = 5;
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    Complex s = sheet(3, 1);
    TimeSeriesOptions options;
    options.flush_seconds = 0;
    TimeSeriesWriter series(path, options);
    for (int n = 0; n < written; ++n) write_frame(series, s, n);
    ::raise(SIGKILL);  // no destructor, no close: what a kill leaves
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(WTERMSIG(status) == SIGKILL);
  const Published p = published(path);
  REQUIRE(p.frames == written);
  REQUIRE(p.status == "running");
  io::QuietErrors quiet;
  const io::File f = io::File::open(path, path.string());
  std::vector<hsize_t> dims;
  REQUIRE(f.read_f64("/frames/4/points", dims)[0] == Approx(0.01 * (0 + 1 + 2 + 3 + 4)));
  REQUIRE(files_in(dir.path) == 3);  // and the killed run's working copy
  {
    TimeSeriesWriter next(path);  // the next series on this path removes it
    REQUIRE(files_in(dir.path) == 3);
  }
  REQUIRE(files_in(dir.path) == 2);
}

TEST_CASE("a reader holding a published file open does not stop the flushes, nor sees its file change") {
  TempDir dir;
  const fs::path path = dir.path / "run.h5";
  Complex s = sheet(2, 1);
  TimeSeriesOptions options;
  options.flush_seconds = 0;
  TimeSeriesWriter series(path, options);
  write_frame(series, s, 0);
  io::QuietErrors quiet;
  const io::File reader = io::File::open(path, path.string());  // HDF5 locks it for reading
  for (int n = 1; n < 5; ++n) write_frame(series, s, n);
  REQUIRE(series.flushed_frames() == 5);
  REQUIRE(reader.members("/frames").size() == 1);  // the file it opened, unchanged
  series.close();
  REQUIRE(published(path).frames == 5);
  REQUIRE(published(path).status == "complete");
}
