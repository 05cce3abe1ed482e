#include "server/nav/coverage.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "server/nav/projection.h"
#include "tests/server/nav/test_scenes.h"

namespace ans::nav {
namespace {

constexpr int V = 64;
const std::vector<float> kAllSeen(V * V, 1.0f);

TEST(Coverage, FullPatchFacingEastCoversItsRectangle) {
  const SceneMaps maps = build_scene_maps(test::box_room(4.0f, 3.0f));
  CoverageState cov;
  reset_coverage(cov, maps, {0.5, 1.5});
  EXPECT_NEAR(cov.explorable_m2(), 3.8 * 2.8, 1e-9);
  // Patch: x in [0.5, 3.7), y in [-0.1, 3.1); explorable: [0.1, 3.9] x [0.1, 2.9].
  const double gained = update_coverage(cov, maps, kAllSeen, V, 0.05, {0.5, 1.5, 0.0});
  EXPECT_NEAR(gained, 3.2 * 2.8, 1e-9);
  EXPECT_NEAR(cov.covered_m2(), 3.2 * 2.8, 1e-9);
  EXPECT_NEAR(cov.covered_fraction(), 3.2 / 3.8, 1e-9);
  EXPECT_EQ(update_coverage(cov, maps, kAllSeen, V, 0.05, {0.5, 1.5, 0.0}), 0.0);  // nothing new
  reset_coverage(cov, maps, {0.5, 1.5});
  EXPECT_EQ(cov.covered_cells, 0);
}

TEST(Coverage, RotatedPoseCoversTheRotatedPatch) {
  const SceneMaps maps = build_scene_maps(test::box_room(4.0f, 3.0f));
  CoverageState cov;
  reset_coverage(cov, maps, {2.0, 1.5});
  // Facing north from (2, 1.5): x in [0.4, 3.6), y in [1.5, 4.7) -> explorable part 3.2 x 1.4.
  update_coverage(cov, maps, kAllSeen, V, 0.05, {2.0, 1.5, kPi / 2});
  EXPECT_NEAR(cov.covered_m2(), 3.2 * 1.4, 1e-9);

  const SceneMaps big = build_scene_maps(test::box_room(10.0f, 10.0f));
  reset_coverage(cov, big, {5.0, 5.0});
  update_coverage(cov, big, kAllSeen, V, 0.05, {3.0, 3.0, kPi / 4});  // the whole 3.2 m square fits, at 45 deg
  EXPECT_NEAR(cov.covered_m2(), 3.2 * 3.2, 0.01 * 3.2 * 3.2);
}

TEST(Coverage, OnlyExploredCellsOfTheExplorableComponentCount) {
  scene::Mesh m = test::box_room(2.0f, 2.0f);
  scene::Mesh other = test::box_room(2.0f, 2.0f);
  for (auto& p : other.positions) p.x() += 2.2f;  // a closed neighbour, seen through a (hypothetical) window
  m.append(other);
  const SceneMaps maps = build_scene_maps(m);
  CoverageState cov;
  reset_coverage(cov, maps, {1.0, 1.0});
  // A wall 2.02 m ahead projects to one patch row: only that row's cells are seen.
  std::vector<float> patch(2 * V * V);
  DepthProjector(ProjectionConfig{}).project(std::vector<float>(128 * 128, 1.52f), patch);
  const std::span<const float> explored(patch.data() + V * V, V * V);
  update_coverage(cov, maps, explored, V, 0.05, {0.1, 1.0, 0.0});
  EXPECT_NEAR(cov.covered_m2(), 0.05 * 1.8, 1e-9);  // the row x in [1.6, 1.65), y over the navigable 0.1..1.9
  update_coverage(cov, maps, kAllSeen, V, 0.05, {1.9, 1.0, 0.0});  // looking into the other room only
  EXPECT_NEAR(cov.covered_m2(), 0.05 * 1.8, 1e-9);
  EXPECT_THROW(update_coverage(cov, maps, std::span<const float>(kAllSeen.data(), 10), V, 0.05, {}), Error);
}

}  // namespace
}  // namespace ans::nav
