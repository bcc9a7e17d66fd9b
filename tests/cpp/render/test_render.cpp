// Off-screen rendering: exact checks through the id buffer (which 2-cells a camera
// sees), both back ends, colours, bad input, PNG files.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "topocoll/complex/builders.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/complex/incidence.hpp"
#include "topocoll/models/subdivision.hpp"
#include "topocoll/render/renderer.hpp"
#include "topocoll/view/view.hpp"

using namespace topocoll;
using namespace topocoll::render;

namespace {

/// One renderer for the file: a context costs tens of milliseconds.
Renderer& shared_renderer() {
  static Renderer r(Backend::osmesa);
  return r;
}

std::vector<std::int64_t> ids_of(const Complex& c, const Camera& cam, int w, int h,
                                 Renderer& r = shared_renderer()) {
  std::vector<std::int64_t> ids(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  r.render_ids(c, Style{}, cam, w, h, ids);
  return ids;
}

std::set<std::int64_t> seen(const std::vector<std::int64_t>& ids) {
  std::set<std::int64_t> out(ids.begin(), ids.end());
  out.erase(-1);
  return out;
}

double coord(const Complex& c, Index v, const char* axis) {
  const auto* col = c.fields(0).find(axis);
  return col ? col->values<double>()[static_cast<std::size_t>(v)] : 0.0;
}

Vec3 centre_of(const Complex& c, CellId face) {
  const auto loop = c.view()->loop_of(static_cast<std::size_t>(face));
  Vec3 s{0, 0, 0};
  for (Index v : loop) {
    s[0] += coord(c, v, "px");
    s[1] += coord(c, v, "py");
    s[2] += coord(c, v, "pz");
  }
  for (double& x : s) x /= static_cast<double>(loop.size());
  return s;
}

Camera top_view(const Vec3& target, double distance) {
  Camera cam;
  cam.projection = Camera::Projection::orthographic;
  cam.fov_degrees = 90.0;  // orthographic: the frame shows distance * tan(45) = distance up and down
  cam.target = target;
  cam.position = Vec3{target[0], target[1], target[2] + distance};
  cam.up = {0, 1, 0};
  return cam;
}

}  // namespace

TEST_CASE("the id buffer of a grid seen from above names the cell under every pixel") {
  const Complex g = grid(4, 2);  // x in [0, 4], y in [0, 2]
  const int w = 400, h = 200;
  // Half height 2 about y = 1 (y from -1 to 3), half width 4 about x = 2 (x from -2 to 6).
  const auto ids = ids_of(g, top_view({2, 1, 0}, 2), w, h);
  std::map<std::pair<int, int>, CellId> cell_at;
  for (CellId f = 0; f < g.count(2); ++f) {
    const Vec3 c = centre_of(g, f);
    cell_at[{static_cast<int>(std::floor(c[0])), static_cast<int>(std::floor(c[1]))}] = f;
  }
  int checked = 0;
  for (int py = 0; py < h; ++py)
    for (int px = 0; px < w; ++px) {
      const double x = -2.0 + (px + 0.5) * 8.0 / w, y = 3.0 - (py + 0.5) * 4.0 / h;
      const double fx = x - std::floor(x), fy = y - std::floor(y);
      if (fx < 0.05 || fx > 0.95 || fy < 0.05 || fy > 0.95) continue;  // near an edge: either side
      const std::int64_t got = ids[static_cast<std::size_t>(py) * w + px];
      if (x < 0 || x > 4 || y < 0 || y > 2) {
        REQUIRE(got == -1);
      } else {
        REQUIRE(got == cell_at.at({static_cast<int>(std::floor(x)), static_cast<int>(std::floor(y))}));
      }
      ++checked;
    }
  CHECK(checked > 50000);
}

TEST_CASE("a sheet of cubes seen from above shows exactly its top faces") {
  const Complex s = sheet(6, 3);
  const auto ids = ids_of(s, top_view({3, 1.5, 0.5}, 4), 480, 480);
  std::set<std::int64_t> top;
  for (CellId f : s.boundary(2))
    if (std::abs(centre_of(s, f)[2] - 1.0) < 1e-12) top.insert(f);
  CHECK(top.size() == 18);
  CHECK(seen(ids) == top);
}

TEST_CASE("a tube shows its near side, and a sphere its front hemisphere") {
  // A ring of 24 x 2 cubes bent into a tube about the y axis (radius 4 to 5).
  Complex t = closed_ring_of_cubes(24, 2);
  auto px = t.fields(0).get("px").values<double>();
  auto pz = t.fields(0).get("pz").values<double>();
  for (std::size_t v = 0; v < px.size(); ++v) {
    const double angle = 2 * 3.14159265358979323846 * px[v] / 24.0, r = 4.0 + pz[v];
    px[v] = r * std::cos(angle);
    pz[v] = r * std::sin(angle);
  }
  Camera side;
  side.direction = {0, 0, 1};  // from +z
  side.up = {0, 1, 0};
  const auto tube_ids = ids_of(t, side, 400, 300);
  const auto visible = seen(tube_ids);
  REQUIRE(!visible.empty());
  for (std::int64_t f : visible) CHECK(centre_of(t, f)[2] > -0.5);  // nothing from the far wall
  // The outer faces facing the camera squarely are all seen.
  for (CellId f : t.boundary(2)) {
    const Vec3 c = centre_of(t, f);
    if (c[2] > 4.9 && std::abs(c[0]) < 1.0) CHECK(visible.contains(f));
  }

  Complex ball = icosahedron();
  models::refine(ball, models::loop_subdivision(), 2);
  Camera front;
  front.direction = {0, 0, 1};
  front.up = {0, 1, 0};
  const auto ball_ids = ids_of(ball, front, 400, 400);
  const auto front_faces = seen(ball_ids);
  for (std::int64_t f : front_faces) CHECK(centre_of(ball, f)[2] > -1e-12);  // the rim is seen edge-on
  int facing = 0;
  for (CellId f = 0; f < ball.count(2); ++f) {
    const Vec3 c = centre_of(ball, f);
    const double n = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (c[2] / n > 0.5) {
      ++facing;
      CHECK(front_faces.contains(f));
    }
  }
  CHECK(facing > 60);
}

TEST_CASE("frames do not change between renders; a process keeps to one back end") {
  const Complex s = sheet(20, 2);
  Renderer& r = shared_renderer();
  CHECK(r.backend() == Backend::osmesa);
  CHECK_THAT(r.description(), Catch::Contains("Core Profile"));
  const Image a = r.render(s, Style{}, Camera{}, 320, 240);
  const Image b = r.render(s, Style{}, Camera{}, 320, 240);
  CHECK(a.rgba == b.rgba);
  CHECK_THROWS_WITH(Renderer(Backend::egl), Catch::Contains("one back end per process"));
  CHECK(Renderer(Backend::automatic).backend() == Backend::osmesa);
  // The fitted camera keeps the whole sheet in the frame: no sheet pixel on the border.
  const auto ids = ids_of(s, Camera{}, 320, 240);
  for (int x = 0; x < 320; ++x) {
    CHECK(ids[static_cast<std::size_t>(x)] == -1);
    CHECK(ids[239 * 320 + static_cast<std::size_t>(x)] == -1);
  }
}

TEST_CASE("colours follow a field: a scalar through the colormap, symbols by category") {
  Complex g = grid(2, 1);
  g.fields(2).add("u", FieldType::float64());
  g.values().set(2, 0, "u", 0.0);
  g.values().set(2, 1, "u", 1.0);
  Style style;
  style.color_by = "u";
  style.edges = false;
  const Image img = shared_renderer().render(g, style, top_view({1, 0.5, 0}, 1), 200, 100);
  auto pixel = [&](int x, int y) {
    const std::size_t k = 4 * (static_cast<std::size_t>(y) * 200 + static_cast<std::size_t>(x));
    return Rgba{img.rgba[k], img.rgba[k + 1], img.rgba[k + 2], img.rgba[k + 3]};
  };
  const Rgba low = pixel(75, 50), high = pixel(125, 50);  // cell 0 at x < 1, cell 1 at x > 1
  CHECK(low[2] > low[0]);                                 // viridis starts dark violet-blue
  CHECK(high[0] > high[2]);                               // and ends yellow
  CHECK(high[1] > high[2]);
  CHECK(pixel(2, 2) == style.background);
  style.color_by = "nope";
  CHECK_THROWS_WITH(shared_renderer().render(g, style, Camera{}, 10, 10),
                    Catch::Contains("no cells have a field 'nope'"));
  style.color_by = "u";
  style.range = std::array<double, 2>{1.0, 1.0};
  CHECK_THROWS_WITH(shared_renderer().render(g, style, Camera{}, 10, 10),
                    Catch::Contains("finite and increasing"));
  CHECK(colormap("viridis", 0.0) == Rgba{0x44, 0x01, 0x54, 255});
  CHECK(colormap("viridis", 1.0) == Rgba{0xfd, 0xe7, 0x25, 255});
  CHECK_THROWS_WITH(colormap("jet", 0.5), Catch::Contains("unknown colormap 'jet'"));
}

TEST_CASE("bad input: sizes, cameras, non-finite positions, an empty complex") {
  Renderer& r = shared_renderer();
  const Complex s = sheet(2, 1);
  for (auto [w, h] : {std::pair{0, 10}, std::pair{10, -1}, std::pair{20000, 10}})
    CHECK_THROWS_WITH(r.render(s, Style{}, Camera{}, w, h), Catch::Contains("each from 1 to 16384"));
  Camera bad;
  bad.fov_degrees = 0;
  CHECK_THROWS_AS(r.render(s, Style{}, bad, 10, 10), ValueError);
  bad = Camera{};
  bad.position = Vec3{1, 1, 1};
  bad.target = Vec3{1, 1, 1};
  CHECK_THROWS_WITH(r.render(s, Style{}, bad, 10, 10), Catch::Contains("finite non-zero"));

  Complex g = grid(3, 1);
  g.values().set(0, 0, "px", std::nan(""));
  const auto ids = ids_of(g, top_view({1.5, 0.5, 0}, 2), 300, 100);
  REQUIRE(r.warnings().size() == 1);
  CHECK_THAT(r.warnings()[0],
             Catch::Contains("1 vertices have non-finite positions") && Catch::Contains("2-cells 0"));
  CHECK(!seen(ids).contains(0));
  CHECK(seen(ids) == std::set<std::int64_t>{1, 2});

  IncidenceData none;
  none.dimension = 2;
  const Complex empty = Complex::from_incidence(none, {}, 2);
  Style style;
  style.background = {10, 20, 30, 255};
  const Image img = r.render(empty, style, Camera{}, 8, 8);
  for (std::size_t k = 0; k < img.rgba.size(); k += 4) CHECK(img.rgba[k + 2] == 30);
}

TEST_CASE("PNG files: written atomically, read back the same") {
  const auto dir = std::filesystem::temp_directory_path() / "topocoll_render_png";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Image img = shared_renderer().render(sheet(3, 1), Style{}, Camera{}, 64, 48);
  save_png(img, dir / "a.png", true);
  const Image back = load_png(dir / "a.png");
  CHECK(back.width == 64);
  CHECK(back.height == 48);
  CHECK(back.rgba == img.rgba);
  save_png(img, dir / "rgb.png");
  const Image rgb = load_png(dir / "rgb.png");
  for (std::size_t k = 0; k < rgb.rgba.size(); ++k) CHECK(rgb.rgba[k] == (k % 4 == 3 ? 255 : img.rgba[k]));
  CHECK_THROWS_AS(save_png(img, dir / "missing" / "b.png"), IoError);
  CHECK_THROWS_AS(save_png(img.rgba, 10, 10, dir / "c.png"), ValueError);
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator{}) == 2);
  CHECK_THROWS_AS(load_png(dir / "nothing.png"), IoError);
}
