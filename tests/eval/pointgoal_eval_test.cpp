// PointGoal over DDS (domain 172): `ans eval --policy pointgoal` against an `ans server` gives, episode by episode,
// the Succ / SPL / steps of the in-process Explorer with the PointGoal policy on the same named episodes and seed.
#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>

#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "common/files.h"
#include "eval/report.h"
#include "server/service/episode_catalog.h"
#include "tests/eval/processes.h"

namespace ans {
namespace {

constexpr int kSteps = 200;
constexpr std::uint64_t kSeed = 4;
constexpr int kEpisodes = 4;

TEST(PointGoalEval, SuccessAndSplOverDdsEqualTheInProcessRun) {
  test::TempDir tmp("ans-pointgoal-eval");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty()) << "scene generation failed";

  // In-process, the eval's order: the k-th file episode of every scene in turn.
  const service::EpisodeCatalog catalog = service::EpisodeCatalog::load(split, kSeed);
  std::vector<service::NamedEpisode> named;
  std::vector<std::string> scene_ids;  // pool ids, as the eval names them
  for (std::uint64_t k = 0; named.size() < kEpisodes; ++k)
    for (const auto& s : catalog.scenes())
      if (named.size() < kEpisodes) named.push_back(catalog.episode(s.id, k)), scene_ids.push_back(s.id);
  std::vector<sim::EpisodeSpec> specs;
  for (const auto& n : named) {
    ASSERT_TRUE(n.spec.goal.has_value()) << n.spec.id << " has no goal";
    specs.push_back(n.spec);
  }
  policies::ExploreConfig config;
  config.sim.max_steps = kSteps;
  config.sim.render_threads = 1;
  config.threads = 1;
  config.mapper.map_size = 480;
  policies::PointGoalPolicy policy(2);
  policies::Explorer explorer(config, motion::MotionModel::builtin("locobot"), policy);
  const std::vector<policies::EpisodeRecord> records = explorer.run(specs);
  std::vector<eval::EpisodeMetrics> expected;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const sim::SceneEntry& entry = catalog.scene(scene_ids[i]);
    expected.push_back(
        eval::episode_metrics(records[i], *entry.model, entry.size_class, true, named[i].geodesic_distance));
  }
  const nlohmann::json expected_summary = eval::summarize(expected);

  const std::string domain = "172";
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "2",
                             "--domain", domain, "--seed", std::to_string(kSeed), "--threads", "1"});
  ASSERT_NE(test::line_starting(server, "server "), "") << "server did not start";
  const std::filesystem::path report = tmp.path / "report";
  test::ChildProcess eval({ANS_BIN, "--log-level", "warn", "eval", "--scenes", split.string(), "--episodes",
                           std::to_string(kEpisodes), "--steps", std::to_string(kSteps), "--envs", "2", "--policy",
                           "pointgoal", "--seed", std::to_string(kSeed), "--report", report.string(), "--domain",
                           domain, "--threads", "1"});
  EXPECT_NE(test::line_starting(eval, "eval: "), "");
  ASSERT_EQ(eval.wait(), 0);

  const nlohmann::json metrics = read_json_file(report / "metrics.json");
  ASSERT_EQ(metrics["episodes"].size(), expected.size());
  int successes = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& m = metrics["episodes"][i];
    const eval::EpisodeMetrics& e = expected[i];
    SCOPED_TRACE(e.episode_id);
    EXPECT_EQ(m["episode_id"], e.episode_id);
    EXPECT_EQ(m["steps"], e.steps);
    EXPECT_EQ(m["success"], e.success);
    EXPECT_DOUBLE_EQ(m["spl"].get<double>(), e.spl);
    EXPECT_NEAR(m["path_length_m"].get<double>(), e.path_length_m, 1e-9);
    successes += e.success ? 1 : 0;
  }
  EXPECT_DOUBLE_EQ(metrics["overall"]["succ"].get<double>(), expected_summary["overall"]["succ"].get<double>());
  EXPECT_DOUBLE_EQ(metrics["overall"]["spl"].get<double>(), expected_summary["overall"]["spl"].get<double>());
  EXPECT_GT(successes, 0) << "no episode reached its goal: the comparison says little";
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
