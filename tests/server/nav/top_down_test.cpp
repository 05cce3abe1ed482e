#include "server/nav/top_down.h"
#include "server/nav/floor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "common/geometry.h"
#include "tests/server/nav/test_scenes.h"

namespace ans::nav {
namespace {

using test::box;
using test::box_room;
using test::floor_quad;

double count_area(const Grid<uint8_t>& g) {
  int64_t n = 0;
  for (uint8_t v : g.data) n += v;
  return static_cast<double>(n) * g.spec.cell_area_m2();
}

constexpr double kCell = 0.05 * 0.05;

TEST(SceneMaps, BoxRoomFloorAndExplorableAreaAreAnalytic) {
  const SceneMaps m = build_scene_maps(box_room(4.0f, 3.0f));
  EXPECT_NEAR(m.floor_z, 0.0, 1e-6);
  EXPECT_NEAR(count_area(m.floor), 12.0, kCell);
  const ExplorableRegion r = m.explorable({2.0, 1.5});
  EXPECT_NEAR(r.area_m2, 3.8 * 2.8, kCell);
  EXPECT_NEAR(m.navigable_area_m2(), 3.8 * 2.8, kCell);
}

TEST(SceneMaps, NavigableIsErodedByTheRobotRadius) {
  for (double radius : {0.0, 0.1, 0.2, 0.3}) {
    NavOptions o;
    o.robot_radius_m = radius;
    const SceneMaps m = build_scene_maps(box_room(4.0f, 3.0f), o);
    // With r = 0 the wall cells on the room's lower/left faces are obstacle (conservative raster): one cell band.
    const double expected = (4.0 - 2 * radius) * (3.0 - 2 * radius);
    const double tol = radius == 0.0 ? (4.0 + 3.0) * 0.05 + kCell : kCell;
    EXPECT_NEAR(m.explorable({2.0, 1.5}).area_m2, expected, tol) << "radius " << radius;
  }
}

scene::Mesh l_room() {
  // Floor [0,4]x[0,2] + [0,2]x[2,4]; walls 0.1 thick around the L.
  scene::Mesh m = floor_quad(0, 0, 4, 2, 0);
  m.append(floor_quad(0, 2, 2, 4, 0));
  const float t = 0.1f, h = 2.5f;
  m.append(box({-t, -t, 0}, {4 + t, 0, h}));
  m.append(box({4, 0, 0}, {4 + t, 2 + t, h}));
  m.append(box({2, 2, 0}, {4, 2 + t, h}));
  m.append(box({2, 2, 0}, {2 + t, 4 + t, h}));
  m.append(box({-t, 4, 0}, {2, 4 + t, h}));
  m.append(box({-t, 0, 0}, {0, 4 + t, h}));
  m.source = "inline:l_room";
  return m;
}

TEST(SceneMaps, LShapedRoomExplorableAreaIsTheErodedL) {
  const SceneMaps m = build_scene_maps(l_room());
  EXPECT_NEAR(count_area(m.floor), 12.0, kCell);
  const double r = 0.1;
  // The union of the two eroded arms plus the reflex corner's square minus the quarter disk around the corner.
  const double eroded = 2 * (4 - 2 * r) * (2 - 2 * r) - (2 - 2 * r) * (2 - 2 * r) + r * r * (1 - kPi / 4);
  EXPECT_NEAR(m.explorable({0.5, 3.5}).area_m2, eroded, kCell);
  EXPECT_EQ(m.explorable({0.5, 3.5}).component, m.explorable({3.5, 0.5}).component);
}

scene::Mesh room_with_table(float top_z) {
  scene::Mesh m = box_room(4.0f, 3.0f);
  m.append(box({1.0f, 1.0f, top_z - 0.05f}, {2.0f, 1.5f, top_z}, "table"));
  return m;
}

TEST(SceneMaps, TableAboveTheRobotIsNoObstacle) {
  const SceneMaps high = build_scene_maps(room_with_table(1.6f));
  EXPECT_NEAR(high.explorable({3.0, 2.5}).area_m2, 3.8 * 2.8, kCell);
  const SceneMaps low = build_scene_maps(room_with_table(1.0f));
  // The footprint 1 x 0.5 m grown by the radius (a rounded rectangle) is lost.
  const double r = 0.1, lost = 1.0 * 0.5 + 2 * (1.0 + 0.5) * r + kPi * r * r;
  EXPECT_NEAR(low.explorable({3.0, 2.5}).area_m2, 3.8 * 2.8 - lost, 4 * kCell);
  // The obstacle grid is conservative: the footprint plus at most the boundary cells.
  int64_t table_cells = 0;
  for (int iy = 0; iy < low.spec.height; ++iy)
    for (int ix = 0; ix < low.spec.width; ++ix) {
      const auto c = low.spec.center_of(ix, iy);
      if (c.x() > 0.5 && c.x() < 2.5 && c.y() > 0.5 && c.y() < 2.0) table_cells += low.obstacle.at(ix, iy);
    }
  EXPECT_GE(table_cells * kCell, 0.5 - 1e-9);
  EXPECT_LE(table_cells * kCell, 0.5 + (1.0 + 0.5 + 0.05) * 0.05 + 1e-9);
  for (int iy = 0; iy < high.spec.height; ++iy)
    for (int ix = 0; ix < high.spec.width; ++ix) {
      const auto c = high.spec.center_of(ix, iy);
      if (c.x() > 0.5 && c.x() < 2.5 && c.y() > 0.5 && c.y() < 2.0) {
        ASSERT_EQ(high.obstacle.at(ix, iy), 0);
      }
    }
}

TEST(SceneMaps, ExplorableRegionIsTheStartsComponentOnly) {
  scene::Mesh m = box_room(2.0f, 2.0f);
  scene::Mesh other = box_room(3.0f, 2.0f);
  for (auto& p : other.positions) p.x() += 2.5f;  // a second closed room, no door
  m.append(other);
  const SceneMaps maps = build_scene_maps(m);
  EXPECT_NEAR(maps.explorable({1.0, 1.0}).area_m2, 1.8 * 1.8, kCell);
  EXPECT_NEAR(maps.explorable({4.0, 1.0}).area_m2, 2.8 * 1.8, kCell);
  EXPECT_NE(maps.explorable({1.0, 1.0}).component, maps.explorable({4.0, 1.0}).component);
}

TEST(SceneMaps, StartOffTheNavigableAreaIsAnError) {
  const SceneMaps m = build_scene_maps(box_room(2.0f, 2.0f));
  EXPECT_THROW(m.explorable({-1.0, 1.0}), Error);
  EXPECT_THROW(m.explorable({0.01, 1.0}), Error);  // inside, but within the radius of the wall, beyond snapping
  EXPECT_NO_THROW(m.explorable({0.08, 1.0}));      // snapped onto the border cell
}

scene::Mesh two_floors() {
  scene::Mesh m = box_room(4.0f, 4.0f, 0.0f);
  m.append(box_room(3.0f, 4.0f, 3.0f));  // upper floor, smaller, 3 m above
  m.source = "inline:two_floors";
  return m;
}

// Candidates come largest first; downward faces (ceilings) and small patches are not floors; table tops are.
TEST(FloorDetection, CandidatesAreUpwardAreasLargestFirst) {
  scene::Mesh m;
  auto quad = [&](float x0, float y0, float x1, float y1, float z, bool up) {
    const auto b = static_cast<uint32_t>(m.positions.size());
    m.positions.insert(m.positions.end(), {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}});
    if (up) m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
    else m.indices.insert(m.indices.end(), {b, b + 2, b + 1, b, b + 3, b + 2});
    m.triangle_material.insert(m.triangle_material.end(), {0, 0});
  };
  m.materials.push_back({});
  quad(0, 0, 5, 5, 0.0f, true);        // floor, 25 m2
  quad(1, 1, 2, 2.5f, 0.72f, true);    // table top, 1.5 m2
  quad(0, 0, 5, 5, 2.8f, false);       // ceiling faces down: not a floor
  quad(3, 3, 3.2f, 3.2f, 0.4f, true);  // 0.04 m2: below min area
  const auto c = floor_candidates(m);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR(c[0].z, 0.0, 1e-6);
  EXPECT_NEAR(c[0].area_m2, 25.0, 1e-4);
  EXPECT_NEAR(c[1].z, 0.72, 1e-5);
  EXPECT_NEAR(c[1].area_m2, 1.5, 1e-4);
}

TEST(FloorDetection, PicksTheFloorOfTheStart) {
  const scene::Mesh m = two_floors();
  EXPECT_NEAR(find_floor_height(m), 0.0, 1e-6);                        // largest area
  EXPECT_NEAR(find_floor_height(m, {Eigen::Vector2d(1, 1), std::nullopt}), 0.0, 1e-6);  // lowest under xy
  EXPECT_NEAR(find_floor_height(m, {Eigen::Vector2d(1, 1), 3.0}), 3.0, 1e-6);
  EXPECT_NEAR(find_floor_height(m, {Eigen::Vector2d(1, 1), 0.0}), 0.0, 1e-6);
  EXPECT_NEAR(find_floor_height(m, {Eigen::Vector2d(3.5, 1), 3.0}), 0.0, 1e-6);  // only the ground floor there
  const SceneMaps upper = build_scene_maps(m, {}, {Eigen::Vector2d(1, 1), 3.0});
  EXPECT_NEAR(upper.floor_z, 3.0, 1e-6);
  EXPECT_NEAR(upper.explorable({1.5, 2.0}).area_m2, 2.8 * 3.8, kCell);
}

TEST(FloorDetection, NoFloorIsAnErrorNamingTheScene) {
  scene::Mesh walls = box({0, 0, 0}, {0.1f, 4, 2.5f}, "wall");  // its top is far too small to be a floor
  walls.source = "inline:walls_only";
  try {
    find_floor_height(walls);
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("inline:walls_only"), std::string::npos) << e.what();
  }
  EXPECT_THROW(find_floor_height(box_room(2, 2), {Eigen::Vector2d(10, 10), std::nullopt}), Error);
}

}  // namespace
}  // namespace ans::nav
