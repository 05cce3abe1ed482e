#include "server/scene/episodes.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "common/files.h"
#include "common/geometry.h"
#include "tests/server/scene/test_files.h"

namespace ans::scene {
namespace {

// Shaped like habitat-lab's Gibson PointNav v1 files, with their extra fields.
const char* kHabitatStyle = R"({"episodes": [
  {"episode_id": "0", "scene_id": "data/scene_datasets/gibson/Allensville.glb",
   "start_position": [-0.51, 0.16, 2.73], "start_rotation": [0, 0.9659258, 0, 0.2588190],
   "info": {"geodesic_distance": 6.26, "difficulty": "medium"},
   "goals": [{"position": [4.91, 0.16, -1.27], "radius": null}],
   "shortest_paths": [[{"position": [0, 0, 0], "rotation": [0, 0, 0, 1], "action": 1}]],
   "start_room": null},
  {"episode_id": 7, "scene_id": "x.glb", "start_position": [1, 2, 3], "start_rotation": [0, 0, 0, 1],
   "goals": [{"position": [0, 0, 0], "radius": 0.2}, {"position": [1, 0, 0]}]}
 ], "note": "top-level extra"})";

TEST(Episodes, ReadsHabitatFileWithExtraFields) {
  const auto dir = testing::make_temp_dir();
  write_json_file(dir / "val.json.gz", nlohmann::json::parse(kHabitatStyle));
  const EpisodeDataset ds = read_episodes(dir / "val.json.gz");
  ASSERT_EQ(ds.episodes.size(), 2u);
  const PointNavEpisode& e = ds.episodes[0];
  EXPECT_EQ(e.episode_id, "0");
  EXPECT_EQ(e.scene_id, "data/scene_datasets/gibson/Allensville.glb");
  EXPECT_TRUE(e.start_position.isApprox(Eigen::Vector3d(-0.51, 0.16, 2.73)));
  ASSERT_TRUE(e.geodesic_distance.has_value());
  EXPECT_DOUBLE_EQ(*e.geodesic_distance, 6.26);
  EXPECT_EQ(e.info["difficulty"], "medium");
  EXPECT_FALSE(e.goals[0].radius.has_value());
  EXPECT_TRUE(e.extra.contains("shortest_paths"));
  EXPECT_EQ(ds.episodes[1].episode_id, "7");
  EXPECT_DOUBLE_EQ(*ds.episodes[1].goals[0].radius, 0.2);
  EXPECT_FALSE(ds.episodes[1].geodesic_distance.has_value());
  EXPECT_EQ(ds.extra["note"], "top-level extra");
}

TEST(Episodes, WriteReadRoundTripKeepsExtras) {
  const auto dir = testing::make_temp_dir();
  EpisodeDataset ds = parse_episodes(nlohmann::json::parse(kHabitatStyle), "inline");
  ds.episodes[1].geodesic_distance = 3.5;
  write_episodes(dir / "out.json.gz", ds);
  const EpisodeDataset back = read_episodes(dir / "out.json.gz");
  ASSERT_EQ(back.episodes.size(), 2u);
  EXPECT_EQ(to_json(back), to_json(ds));
  EXPECT_DOUBLE_EQ(*back.episodes[1].geodesic_distance, 3.5);
  EXPECT_TRUE(back.episodes[0].extra.contains("start_room"));
  // Plain .json works too and is valid habitat JSON.
  write_episodes(dir / "out.json", ds);
  const auto j = read_json_file(dir / "out.json");
  EXPECT_TRUE(j["episodes"][0]["goals"][0]["radius"].is_null());
  EXPECT_EQ(j["episodes"][1]["info"]["geodesic_distance"], 3.5);
}

TEST(Episodes, MalformedEpisodeNamesFileAndIndex) {
  auto j = nlohmann::json::parse(kHabitatStyle);
  j["episodes"][1]["start_position"] = {1, 2};
  try {
    parse_episodes(j, "bad.json.gz");
    FAIL() << "expected ans::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.json.gz"), std::string::npos) << msg;
    EXPECT_NE(msg.find("episode 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("start_position"), std::string::npos) << msg;
  }
  auto k = nlohmann::json::parse(kHabitatStyle);
  k["episodes"][0].erase("goals");
  EXPECT_THROW(parse_episodes(k, "x"), Error);
  EXPECT_THROW(parse_episodes(nlohmann::json::parse("[1, 2]"), "x"), Error);
  EXPECT_THROW(read_episodes("/nonexistent/episodes.json.gz"), Error);
}

TEST(Episodes, HabitatYawToWorldHeading) {
  // Identity: the agent looks along habitat -z, which is world +y (north).
  EXPECT_NEAR(habitat_rotation_to_heading({0, 0, 0, 1}), kPi / 2, 1e-12);
  // Yaw +90 deg about +y turns -z toward -x (counter-clockwise seen from above): world heading pi.
  const double s = std::sin(kPi / 4), c = std::cos(kPi / 4);
  EXPECT_NEAR(std::abs(habitat_rotation_to_heading({0, s, 0, c})), kPi, 1e-12);
  // Yaw -90 deg: facing +x in both frames, world heading 0.
  EXPECT_NEAR(habitat_rotation_to_heading({0, -s, 0, c}), 0.0, 1e-12);
  // The forward vector agrees with the position mapping.
  const Eigen::Vector3d fwd_habitat(-1, 0, 0);  // after yaw +90
  const Eigen::Vector3d fwd_world = habitat_to_world(fwd_habitat);
  EXPECT_NEAR(std::abs(std::atan2(fwd_world.y(), fwd_world.x())), kPi, 1e-12);
  // Round trips, and an unnormalised quaternion is accepted.
  for (double theta : {-3.0, -1.0, 0.0, 0.5, 2.0, 3.1}) {
    EXPECT_NEAR(wrap_angle(habitat_rotation_to_heading(heading_to_habitat_rotation(theta)) - theta), 0.0, 1e-9);
    EXPECT_NEAR(heading_to_habitat_rotation(theta).norm(), 1.0, 1e-12);
  }
  EXPECT_NEAR(habitat_rotation_to_heading({0, -2 * s, 0, 2 * c}), 0.0, 1e-12);
  EXPECT_TRUE(world_to_habitat(habitat_to_world({1, 2, 3})).isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE(habitat_to_world({1, 2, 3}).isApprox(Eigen::Vector3d(1, -3, 2)));
}

}  // namespace
}  // namespace ans::scene
