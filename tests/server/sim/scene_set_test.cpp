// Episodes of scenes (server/sim/scene_set.h): exploration without an episodes file starts at random navigable
// poses; PointGoal without goals is refused with a message that says why (issue 14: it used to end "in ").
#include "server/sim/scene_set.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::sim {
namespace {

std::vector<SceneEntry> lone_room() {
  SceneEntry e;
  e.id = "room";
  e.file = "room.glb";
  e.size_class = "small";
  e.model = SceneModel::build(testing::box_room(4.0f, 3.0f));
  return {e};
}

TEST(SceneSet, ExplorationWithoutAnEpisodesFileStartsAtRandomPoses) {
  const std::vector<EpisodeSpec> episodes = make_episodes(lone_room(), 3, 7);
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_EQ(episodes[2].id, "room:2");
  EXPECT_FALSE(episodes[0].goal.has_value());
}

TEST(SceneSet, PointGoalWithoutGoalsSaysWhy) {
  for (const std::filesystem::path& file : {std::filesystem::path(), std::filesystem::path("/nonexistent/eps.json.gz")}) {
    try {
      make_episodes(lone_room(), 2, 7, file, /*goals=*/true);
      ADD_FAILURE() << "PointGoal without goals was accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("scene room"), std::string::npos) << what;
      EXPECT_NE(what.find(file.empty() ? "no episodes file" : "/nonexistent/eps.json.gz does not exist"),
                std::string::npos)
          << what;
      EXPECT_NE(what.back(), ' ') << what;
    }
  }
}

}  // namespace
}  // namespace ans::sim
