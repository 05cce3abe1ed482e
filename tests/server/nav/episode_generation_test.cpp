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
