#include "trainer/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "common/error.h"

namespace ans::trainer {
namespace {
namespace fs = std::filesystem;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string read(const fs::path& p) {
  std::ostringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

std::string eval_json(const std::string& policy, double cov_a, double cov_b) {
  std::ostringstream o;
  o << R"({"run": {"policy": ")" << policy << R"(", "steps": 100}, "overall": {"cov_m2": )" << (cov_a + cov_b) / 2
    << R"(, "pct_cov": 0.5}, "per_size_class": {"small": {"pct_cov": 0.6}}, "episodes": [)"
    << R"({"episode_id": "s0:0", "scene_id": "s0", "cov_m2": )" << cov_a << R"(, "pct_cov": 0.4},)"
    << R"({"episode_id": "s1:0", "scene_id": "s1", "cov_m2": )" << cov_b << R"(, "pct_cov": 0.6}]})";
  return o.str();
}

TEST(TrainerReport, ComparesEvalsEpisodeByEpisodeWithLinks) {
  const fs::path dir = fs::temp_directory_path() / ("ans-report-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  write(dir / "run/metrics.jsonl", "{\"wall_s\": 1, \"slam_loss\": 2}\n{\"wall_s\": 2, \"slam_loss\": 1}\n");
  write(dir / "eval-ans/metrics.json", eval_json("ans", 3.25, 7.5));
  write(dir / "eval-fbe/metrics.json", eval_json("fbe", 11.0, 13.75));
  const auto out = write_html_report(dir / "run", {parse_eval_link("trained=" + (dir / "eval-ans").string()),
                                                   parse_eval_link("FBE=" + (dir / "eval-fbe").string())});
  const std::string html = read(out);
  EXPECT_NE(html.find("<h2>Evaluation</h2>"), std::string::npos);
  EXPECT_NE(html.find("href='../eval-ans/index.html'>trained</a>"), std::string::npos);
  EXPECT_NE(html.find("href='../eval-fbe/index.html'>FBE</a>"), std::string::npos);
  // One row per episode with both evals' Cov side by side.
  EXPECT_NE(html.find("<td>s1:0</td><td>s1</td><td>7.50 / 0.600</td><td>13.75 / 0.600</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>%Cov small</td>"), std::string::npos);
  EXPECT_THROW(write_html_report(dir / "run", {{"gone", dir / "nowhere"}}), Error);
  EXPECT_THROW(parse_eval_link("no-equals-sign"), Error);
  fs::remove_all(dir);
}

// Records carry what changed since the previous one (an episode metric only when an episode ended): the table shows
// each metric's newest value, not the last record's nulls.
TEST(TrainerReport, ShowsTheNewestValueOfEachMetric) {
  const fs::path dir = fs::temp_directory_path() / ("ans-report-latest-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  write(dir / "run/metrics.jsonl",
        "{\"wall_s\": 1, \"slam_loss\": 2, \"episode_covered_m2\": 5.5}\n"
        "{\"wall_s\": 2, \"slam_loss\": 1, \"episode_covered_m2\": null}\n");
  const std::string html = read(write_html_report(dir / "run", {}));
  EXPECT_NE(html.find("<tr><td>episode_covered_m2</td><td>5.5</td></tr>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>slam_loss</td><td>1</td></tr>"), std::string::npos);
  EXPECT_EQ(html.find("null"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ans::trainer
