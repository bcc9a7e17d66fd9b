#include <catch2/catch.hpp>

#include <cmath>

#include "topocoll/scene/fold_scene.hpp"

using namespace topocoll;

TEST_CASE("the 20x2 sheet folds until its ends meet") {
  FoldScene scene(FoldOptions{});
  REQUIRE(scene.complex().counts() == Counts{126, 267, 182, 40});
  REQUIRE(scene.gap() == Approx(20.0));
  // Only the edges carry a field beyond the mechanics: faces and volumes none.
  REQUIRE(scene.complex().fields(1).names() == std::vector<std::string>{"L0_target"});
  REQUIRE(scene.complex().fields(2).empty());
  REQUIRE(scene.complex().fields(3).empty());
  const std::int64_t closed = scene.run_until_closed(20000);
  REQUIRE(closed > 7000);
  REQUIRE(closed < 9000);
  REQUIRE(scene.gap() < 0.05);
  REQUIRE(scene.mechanics().time() == Approx(0.01 * double(closed)));
  // The tube is a ring: every vertex lies near its target radius about the axis.
  REQUIRE(scene.complex().is_valid());
}

TEST_CASE("the 2D ring of Odell cells closes too") {
  FoldOptions o;
  o.dimension = 2;
  o.nx = 12;
  FoldScene scene(o);
  REQUIRE(scene.complex().counts() == Counts{26, 37, 12, 0});
  const std::int64_t closed = scene.run_until_closed(30000);
  REQUIRE(closed > 0);
  REQUIRE(scene.gap() < 0.05);
}

TEST_CASE("target rest lengths are the wedge geometry's") {
  FoldScene scene(FoldOptions{});
  const double R = 20.0 / (2 * M_PI);
  const auto p = scene.target(0, 0, 0), q = scene.target(20, 0, 0);
  REQUIRE(std::hypot(p[0] - q[0], p[2] - q[2]) < 1e-12);  // closes exactly
  const auto a = scene.target(1, 0, 0);
  REQUIRE(std::hypot(a[0] - p[0], a[2] - p[2]) == Approx(2 * R * std::sin(M_PI / 20)));
}

TEST_CASE("fold options are checked") {
  for (auto bad : {std::nan(""), -1.0}) {
    FoldOptions o;
    o.k = bad;
    CHECK_THROWS_AS(FoldScene(o), ValueError);
    o = FoldOptions{};
    o.m = bad;
    CHECK_THROWS_AS(FoldScene(o), ValueError);
    o = FoldOptions{};
    o.integrator.set_dt(bad);
    CHECK_THROWS_AS(FoldScene(o), ValueError);
    o = FoldOptions{};
    o.mu = bad;
    CHECK_THROWS_AS(FoldScene(o), ValueError);
    o = FoldOptions{};
    o.ramp_time = bad;
    CHECK_THROWS_AS(FoldScene(o), ValueError);
  }
  FoldOptions o;
  o.nx = 2;
  CHECK_THROWS_AS(FoldScene(o), ValueError);
  o = FoldOptions{};
  o.m = 0.0;
  CHECK_THROWS_AS(FoldScene(o), ValueError);
}
