#include "server/nav/episode_generation.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "server/nav/fast_marching.h"
#include "tests/server/nav/test_scenes.h"

namespace ans::nav {
namespace {

scene::Mesh room_with_partition() {
  scene::Mesh m = test::box_room(6.0f, 4.0f);
  m.append(test::box({2.95f, 0.0f, 0.0f}, {3.05f, 3.0f, 2.5f}, "partition"));  // a wall with a 1 m gap at the top
  return m;
}

TEST(EpisodeGeneration, EpisodesRespectRangeRatioAndNavigability) {
  const SceneMaps maps = build_scene_maps(room_with_partition());
  EpisodeGenConfig cfg;
  cfg.episodes = 40;
  cfg.difficulty = Difficulty::Medium;
  Rng rng = make_rng(7);
  const auto eps = generate_pointnav_episodes(maps, "room.glb", cfg, rng);
  ASSERT_EQ(eps.size(), 40u);
  FastMarching fm;
  int straight = 0;
  for (const auto& ep : eps) {
    EXPECT_EQ(ep.scene_id, "room.glb");
    ASSERT_TRUE(ep.geodesic_distance.has_value());
    const double d = *ep.geodesic_distance;
    EXPECT_GE(d, 3.0);
    EXPECT_LE(d, 5.0);
    const Eigen::Vector3d s = scene::habitat_to_world(ep.start_position);
    const Eigen::Vector3d g = scene::habitat_to_world(ep.goals.at(0).position);
    EXPECT_NEAR(s.z(), maps.floor_z, 1e-9);
    const auto sc = maps.spec.cell_of(s.x(), s.y()), gc = maps.spec.cell_of(g.x(), g.y());
    EXPECT_TRUE(maps.navigable.at(sc.x(), sc.y()));
    EXPECT_TRUE(maps.navigable.at(gc.x(), gc.y()));
    EXPECT_NEAR(geodesic_distance(fm, maps.spec, maps.navigable.data, s.head<2>(), g.head<2>()), d, 1e-6);
    const double euclid = (g - s).norm();
    EXPECT_NEAR(ep.info.at("euclidean_distance").get<double>(), euclid, 1e-9);
    EXPECT_GE(d, euclid - 1e-6);
    straight += d / euclid < cfg.min_ratio;
    EXPECT_EQ(ep.goals[0].radius, 0.2);
  }
  EXPECT_LT(straight, 20);  // straight paths are mostly rejected
}

// The paper's harder PointGoal splits: around the partition (ratio >= 2, checked by our own Fast Marching), and
// far (> 10 m) in a 14 m corridor with two partitions.
TEST(EpisodeGeneration, HardGedrAndHardDistSplits) {
  const SceneMaps maps = build_scene_maps(room_with_partition());
  EpisodeGenConfig cfg;
  cfg.episodes = 20;
  cfg.difficulty = parse_difficulty("hard-gedr");
  Rng rng = make_rng(3);
  const auto eps = generate_pointnav_episodes(maps, "room.glb", cfg, rng);
  ASSERT_EQ(eps.size(), 20u);
  FastMarching fm;
  for (const auto& ep : eps) {
    const Eigen::Vector3d s = scene::habitat_to_world(ep.start_position), g = scene::habitat_to_world(ep.goals.at(0).position);
    const double geo = geodesic_distance(fm, maps.spec, maps.navigable.data, s.head<2>(), g.head<2>());
    EXPECT_GE(geo / (g - s).norm(), 2.0 - 1e-9);
    EXPECT_EQ(ep.info.at("difficulty"), "hard-gedr");
    // Start and goal on either side of the partition (x = 3 m): a same-side pair cannot reach ratio 2 here.
    EXPECT_LT((s.x() - 3.0) * (g.x() - 3.0), 0.0);
  }
  scene::Mesh corridor = test::box_room(14.0f, 3.0f);
  corridor.append(test::box({4.95f, 0.0f, 0.0f}, {5.05f, 2.0f, 2.5f}, "p1"));
  corridor.append(test::box({9.95f, 1.0f, 0.0f}, {10.05f, 3.0f, 2.5f}, "p2"));
  const SceneMaps far = build_scene_maps(corridor);
  cfg.difficulty = parse_difficulty("hard-dist");
  cfg.episodes = 10;
  const auto far_eps = generate_pointnav_episodes(far, "corridor.glb", cfg, rng);
  ASSERT_EQ(far_eps.size(), 10u);
  for (const auto& ep : far_eps) {
    EXPECT_GT(*ep.geodesic_distance, 10.0);
    EXPECT_EQ(ep.info.at("difficulty"), "hard-dist");
  }
  // The 6 x 4 m room has no 10 m path: none, with a warning.
  EXPECT_TRUE(generate_pointnav_episodes(maps, "room.glb", cfg, rng).empty());
}

TEST(EpisodeGeneration, ImpossibleRangesGiveFewerEpisodesAndBadNamesThrow) {
  const SceneMaps maps = build_scene_maps(test::box_room(2.0f, 2.0f));
  EpisodeGenConfig cfg;
  cfg.episodes = 5;
  cfg.difficulty = Difficulty::Hard;  // >= 5 m cannot fit in a 2 m room
  cfg.start_tries = 3;
  Rng rng = make_rng(1);
  EXPECT_TRUE(generate_pointnav_episodes(maps, "small", cfg, rng).empty());
  EXPECT_THROW(parse_difficulty("extreme"), Error);
  EXPECT_EQ(parse_difficulty("easy"), Difficulty::Easy);
  EXPECT_NEAR(largest_component_area_m2(maps), 1.8 * 1.8, 1e-9);
}

}  // namespace
}  // namespace ans::nav
