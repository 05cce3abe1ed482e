#include "server/sim/collision.h"

#include "common/error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ans::sim {
namespace {

// A 6 m x 6 m grid centred on the origin, navigable where `inside(x, y)` holds at the cell centre.
template <typename F>
nav::Grid<uint8_t> make_grid(F inside) {
  nav::GridSpec spec;
  spec.cell_m = 0.05;
  spec.origin = {-3.0, -3.0};
  spec.width = spec.height = 120;
  nav::Grid<uint8_t> g(spec, 0);
  for (int iy = 0; iy < spec.height; ++iy)
    for (int ix = 0; ix < spec.width; ++ix) {
      const Eigen::Vector2d c = spec.center_of(ix, iy);
      g.at(ix, iy) = inside(c.x(), c.y()) ? 1 : 0;
    }
  return g;
}

TEST(CollisionMap, FreeMoveIsExactAndNotCollided) {
  const CollisionMap map(make_grid([](double x, double y) { return std::abs(x) < 2.5 && std::abs(y) < 2.5; }));
  const SlideResult r = map.slide({0.0, 0.0}, {0.25 * std::cos(0.3), 0.25 * std::sin(0.3)});
  EXPECT_NEAR(r.position.x(), 0.25 * std::cos(0.3), 1e-9);
  EXPECT_NEAR(r.position.y(), 0.25 * std::sin(0.3), 1e-9);
  EXPECT_FALSE(r.collided);
}

TEST(CollisionMap, SignedDistanceIsZeroOnTheCellBorder) {
  const CollisionMap map(make_grid([](double x, double) { return x < 1.0; }));
  EXPECT_NEAR(map.signed_distance(1.0, 0.025), 0.0, 1e-6);
  EXPECT_NEAR(map.signed_distance(0.5, 0.025), 0.5, 0.01);
  EXPECT_NEAR(map.signed_distance(1.5, 0.025), -0.5, 0.01);
  const Eigen::Vector2d n = map.normal(1.0, 0.025);
  EXPECT_NEAR(n.x(), -1.0, 1e-6);
}

TEST(CollisionMap, HeadOnIntoWallStopsAtWallAndCollides) {
  const CollisionMap map(make_grid([](double x, double) { return x < 1.0; }));
  const SlideResult r = map.slide({0.9, 0.025}, {0.25, 0.0});
  EXPECT_TRUE(r.collided);
  EXPECT_LT(r.position.x(), 1.0);
  EXPECT_GT(r.position.x(), 0.97);
  EXPECT_NEAR(r.position.y(), 0.025, 0.01);
  EXPECT_TRUE(map.free(r.position.x(), r.position.y()));
}

// A wall at an angle: moving into it at 30 deg keeps the tangential component, like habitat's navmesh sliding.
TEST(CollisionMap, SlidesAlongAnAngledWall) {
  for (double wall_deg : {0.0, 20.0, 37.0, 45.0, 63.0, 90.0, 150.0}) {
    const double a = wall_deg * M_PI / 180.0;
    const Eigen::Vector2d u(std::cos(a), std::sin(a));   // along the wall
    const Eigen::Vector2d n(-std::sin(a), std::cos(a));  // into the free side
    const CollisionMap map(make_grid([&](double x, double y) { return Eigen::Vector2d(x, y).dot(n) < 0.0; }));
    // Start 5 cm from the wall on the free side (n . p < 0), move 0.25 m at 30 deg into the wall.
    const Eigen::Vector2d start = -0.05 * n;
    const double into = M_PI / 6.0;
    const Eigen::Vector2d d = 0.25 * (std::cos(into) * u + std::sin(into) * n);
    const SlideResult r = map.slide(start, d);
    SCOPED_TRACE(wall_deg);
    EXPECT_TRUE(r.collided);
    EXPECT_TRUE(map.free(r.position.x(), r.position.y()));
    // Along the wall: the whole tangential component (0.25 cos 30 = 0.2165 m), within a cell's rasterisation error.
    EXPECT_NEAR((r.position - start).dot(u), 0.25 * std::cos(into), 0.02);
    // Across: it ended at the wall, not bounced back; the smooth boundary may cut a staircase corner by < 2 cm.
    const double across = r.position.dot(n);
    EXPECT_LT(across, 0.02);
    EXPECT_GT(across, -0.045);
  }
}

TEST(CollisionMap, ParallelToWallDoesNotCollide) {
  const CollisionMap map(make_grid([](double x, double) { return x < 1.0; }));
  const SlideResult r = map.slide({0.9, 0.0}, {0.0, 0.25});
  EXPECT_FALSE(r.collided);
  EXPECT_NEAR(r.position.y(), 0.25, 1e-9);
}

TEST(CollisionMap, CornerStopsBothComponents) {
  const CollisionMap map(make_grid([](double x, double y) { return x < 1.0 && y < 1.0; }));
  const SlideResult r = map.slide({0.9, 0.9}, {0.2, 0.2});
  EXPECT_TRUE(r.collided);
  EXPECT_TRUE(map.free(r.position.x(), r.position.y()));
  EXPECT_GT(r.position.x(), 0.95);
  EXPECT_GT(r.position.y(), 0.95);
}

TEST(CollisionMap, RejectsEmptyGrid) {
  EXPECT_THROW(CollisionMap{nav::Grid<uint8_t>{}}, ans::Error);
}

}  // namespace
}  // namespace ans::sim
