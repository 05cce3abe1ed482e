// Habitat-layout datasets on a two-storey scene (server/sim/habitat_dataset.h): each episode runs on the floor of its
// start, with that floor's maps and ground truth; a start in mid-air is named and skipped.
#include "server/sim/habitat_dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "common/error.h"
#include "server/scene/episodes.h"
#include "server/scene/exporter.h"
#include "server/sim/simulator.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::sim {
namespace {

namespace fs = std::filesystem;

// A 6 x 4 m ground-floor room (floor z 0, ceiling 2.5) under a 3 x 4 m upper room whose floor is at z 2.8.
scene::Mesh two_storey() {
  scene::Mesh m = testing::box_room(6.0f, 4.0f);
  scene::Mesh upper = testing::box_room(3.0f, 4.0f);
  for (Eigen::Vector3f& p : upper.positions) p.z() += 2.8f;
  m.append(upper);
  m.source = "test:two_storey";
  return m;
}

scene::PointNavEpisode at(const std::string& id, double x, double y, double z) {
  scene::PointNavEpisode e;
  e.episode_id = id;
  e.scene_id = "house/house.glb";
  e.start_position = scene::world_to_habitat({x, y, z});
  e.start_rotation = scene::heading_to_habitat_rotation(0.0);
  e.goals.push_back({scene::world_to_habitat({x, y + 0.5, z}), 0.2});
  return e;
}

TEST(HabitatDataset, EachEpisodeRunsOnTheFloorOfItsStart) {
  const fs::path dir = fs::temp_directory_path() / ("ans-two-storey-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "scenes" / "house");
  scene::export_glb(two_storey(), dir / "scenes" / "house" / "house.glb");
  scene::EpisodeDataset d;
  d.episodes = {at("ground", 4.5, 2.0, 0.0), at("upstairs", 1.5, 2.0, 2.8), at("ground-again", 1.0, 1.0, 0.0),
                at("mid-air", 4.5, 2.0, 2.8)};  // above the ground room, where no upper floor is
  scene::write_episodes(dir / "val.json.gz", d);
  DatasetConfig c;
  c.episodes_file = dir / "val.json.gz";
  c.scene_dir = dir / "scenes";
  const Dataset got = load_habitat_dataset(c);
  ASSERT_EQ(got.episodes.size(), 3u);
  ASSERT_EQ(got.scenes.size(), 1u);
  EXPECT_EQ(got.scene_of, (std::vector<std::size_t>{0, 0, 0}));
  ASSERT_EQ(got.skipped.size(), 1u);
  EXPECT_NE(got.skipped[0].find("episode mid-air of house/house.glb"), std::string::npos) << got.skipped[0];
  EXPECT_NE(got.skipped[0].find("off the navigable area (floor z 0"), std::string::npos) << got.skipped[0];
  const auto& ground = got.episodes[0].scene;
  const auto& upstairs = got.episodes[1].scene;
  EXPECT_EQ(got.episodes[2].scene, ground);  // the ground floor is built once
  EXPECT_NE(upstairs, ground);
  EXPECT_NEAR(ground->floor_z(), 0.0, 0.05);
  EXPECT_NEAR(upstairs->floor_z(), 2.8, 0.05);
  EXPECT_EQ(&upstairs->render_scene(), &ground->render_scene());  // one renderer scene for the mesh
  const double ground_m2 = ground->explorable({4.5, 2.0}).area_m2;
  const double upper_m2 = upstairs->explorable({1.5, 2.0}).area_m2;
  EXPECT_GT(ground_m2, 18.0);
  EXPECT_LT(upper_m2, 12.0);
  EXPECT_GT(upper_m2, 8.0);

  // The simulator puts the upstairs episode on the upper floor: it sees and covers what the same room standing
  // alone on the ground gives (the ceiling of the room below is not its floor).
  EpisodeSpec alone = got.episodes[1];
  alone.scene = SceneModel::build(testing::box_room(3.0f, 4.0f));
  alone.T_world_start = {1.5, 2.0, 0.0};
  SimConfig sc;
  sc.render_threads = 1;
  Simulator sim(sc, motion::MotionModel::builtin("ideal"), 2);
  sim.reset(0, got.episodes[1]);
  sim.reset(1, alone);
  for (int k = 0; k < 12; ++k) sim.step(std::vector<motion::Action>{motion::Action::TurnLeft, motion::Action::TurnLeft});
  EXPECT_GT(sim.result(0).covered_m2, 1.0);
  EXPECT_NEAR(sim.result(0).covered_m2, sim.result(1).covered_m2, 0.05 * sim.result(1).covered_m2);
  EXPECT_NEAR(sim.result(0).coverage_ratio, sim.result(1).coverage_ratio, 0.05);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ans::sim
