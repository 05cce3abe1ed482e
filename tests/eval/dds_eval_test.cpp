// A server, two agent workers and an eval client as separate `ans` processes on loopback (domain 150): the eval's
// episodes give exactly the metrics of the in-process Explorer on the same named episodes and seed, while the
// workers keep stepping their own environments on the same server. A server with another camera (domain 187):
// the eval client maps with the camera the server's status names.
#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>

#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "common/files.h"
#include "server/service/episode_catalog.h"
#include "tests/eval/processes.h"

namespace ans {
namespace {

constexpr int kSteps = 150;
constexpr std::uint64_t kSeed = 3;

// `ans eval` of `episodes` FBE episodes of split through the server on `domain`; returns its metrics.json ({} when
// it failed: the test's expectations then say so).
nlohmann::json run_eval(const std::filesystem::path& split, const std::filesystem::path& report, int episodes,
                        const std::string& domain) {
  test::ChildProcess eval({ANS_BIN, "--log-level", "warn", "eval", "--scenes", split.string(), "--episodes",
                           std::to_string(episodes), "--steps", std::to_string(kSteps), "--envs", "2", "--policy",
                           "fbe", "--seed", std::to_string(kSeed), "--report", report.string(), "--domain", domain,
                           "--threads", "1"});
  EXPECT_NE(test::line_starting(eval, "eval: "), "");
  if (eval.wait() != 0) return nlohmann::json::object();
  return read_json_file(report / "metrics.json");
}

// The in-process Explorer (FBE, 2 envs) on `specs` with the given camera: what the eval over DDS must equal.
std::vector<policies::EpisodeRecord> run_in_process(const std::vector<sim::EpisodeSpec>& specs,
                                                    double camera_height_m = 1.25, double hfov_deg = 90.0) {
  policies::ExploreConfig config;
  config.sim.max_steps = kSteps;
  config.sim.render_threads = 1;
  config.sim.camera.height_m = camera_height_m;
  config.sim.camera.hfov_deg = hfov_deg;
  config.threads = 1;
  config.mapper.map_size = 480;
  policies::FbePolicy policy(2);
  policies::Explorer explorer(config, motion::MotionModel::builtin("locobot"), policy);
  return explorer.run(specs);
}

TEST(DdsEval, TwoWorkersAndAnEvalClientMatchTheInProcessRun) {
  test::TempDir tmp("ans-dds-eval");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty()) << "scene generation failed";

  // In-process first (it also writes the scenes' map caches the server then reads).
  const service::EpisodeCatalog catalog = service::EpisodeCatalog::load(split, kSeed);
  std::vector<sim::EpisodeSpec> specs;
  for (std::uint64_t k = 0; k < 2; ++k)
    for (const auto& s : catalog.scenes()) specs.push_back(catalog.episode(s.id, k).spec);  // eval's order
  const std::vector<policies::EpisodeRecord> expected = run_in_process(specs);

  const std::string domain = "150";
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "6",
                             "--domain", domain, "--seed", std::to_string(kSeed), "--threads", "1"});
  ASSERT_NE(test::line_starting(server, "server "), "") << "server did not start";
  test::ChildProcess w1({ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2", "--steps",
                         "100", "--domain", domain, "--threads", "1"});
  test::ChildProcess w2({ANS_BIN, "--log-level", "warn", "agent", "--policy", "fbe", "--envs", "2", "--steps", "60",
                         "--map-size", "240", "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(w1, "agent "), "");
  ASSERT_NE(test::line_starting(w2, "agent "), "");

  const std::filesystem::path report = tmp.path / "report";
  const nlohmann::json metrics = run_eval(split, report, 4, domain);
  ASSERT_TRUE(metrics.contains("episodes")) << "the eval failed";
  ASSERT_EQ(metrics["episodes"].size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& m = metrics["episodes"][i];
    const policies::EpisodeRecord& r = expected[i];
    SCOPED_TRACE(r.episode_id);
    EXPECT_EQ(m["episode_id"], r.episode_id);
    EXPECT_EQ(m["steps"], r.steps);
    EXPECT_EQ(m["collisions"], r.collisions);
    EXPECT_DOUBLE_EQ(m["cov_m2"].get<double>(), r.covered_m2());
    EXPECT_DOUBLE_EQ(m["pct_cov"].get<double>(), r.coverage_ratio());
    EXPECT_DOUBLE_EQ(m["explorable_m2"].get<double>(), r.explorable_m2);
    EXPECT_NEAR(m["path_length_m"].get<double>(), r.path_length_m, 1e-9);
  }
  EXPECT_TRUE(std::filesystem::exists(report / "index.html"));
  EXPECT_TRUE(std::filesystem::exists(report / "maps" / "gen_val_s5_0000_0.png"));

  // The workers were stepping all along and leave cleanly; so does the server.
  EXPECT_EQ(w1.stop(SIGINT), 0);
  EXPECT_EQ(w2.stop(SIGINT), 0);
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

// `ans server --camera-height 0.8 --hfov 75` (a lower robot, a narrower lens): the eval client, given no camera,
// projects depth with the server's (from its status), so its episodes equal the in-process run with that camera,
// and differ from one mapped with the default camera.
TEST(DdsEval, TheEvalMapsWithTheServersCamera) {
  test::TempDir tmp("ans-dds-eval-camera");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty()) << "scene generation failed";
  const service::EpisodeCatalog catalog = service::EpisodeCatalog::load(split, kSeed);
  std::vector<sim::EpisodeSpec> specs;
  for (std::uint64_t k = 0; k < 2; ++k) specs.push_back(catalog.episode(catalog.scenes()[0].id, k).spec);
  const std::vector<policies::EpisodeRecord> expected = run_in_process(specs, 0.8, 75.0);
  const std::vector<policies::EpisodeRecord> default_camera = run_in_process(specs);

  const std::string domain = "187";
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "2",
                             "--domain", domain, "--seed", std::to_string(kSeed), "--threads", "1",
                             "--camera-height", "0.8", "--hfov", "75"});
  ASSERT_NE(test::line_starting(server, "server "), "") << "server did not start";
  const nlohmann::json metrics = run_eval(split, tmp.path / "report", 2, domain);
  ASSERT_TRUE(metrics.contains("episodes")) << "the eval failed";
  ASSERT_EQ(metrics["episodes"].size(), expected.size());
  bool differs_from_default = false;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& m = metrics["episodes"][i];
    SCOPED_TRACE(expected[i].episode_id);
    EXPECT_EQ(m["steps"], expected[i].steps);
    EXPECT_DOUBLE_EQ(m["cov_m2"].get<double>(), expected[i].covered_m2());
    EXPECT_NEAR(m["path_length_m"].get<double>(), expected[i].path_length_m, 1e-9);
    differs_from_default |= std::abs(default_camera[i].covered_m2() - expected[i].covered_m2()) > 1e-9;
  }
  EXPECT_TRUE(differs_from_default) << "the camera changed nothing: this test could not tell the cameras apart";
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
