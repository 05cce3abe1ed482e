#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "trainer/metrics.h"

namespace ans::trainer {
namespace {

TEST(MapScores, HandComputedIouAndF1) {
  const std::vector<float> pred{0.9f, 0.8f, 0.1f, 0.2f, 0.7f}, truth{1, 0, 1, 0, 1};
  const MapScores s = score_map(pred, truth);
  EXPECT_EQ(s.true_pos, 2);
  EXPECT_EQ(s.false_pos, 1);
  EXPECT_EQ(s.false_neg, 1);
  EXPECT_EQ(s.true_neg, 1);
  EXPECT_DOUBLE_EQ(s.iou(), 0.5);
  EXPECT_DOUBLE_EQ(s.f1(), 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(MapScores{}.iou(), 1.0);
  EXPECT_THROW(score_map(pred, std::vector<float>{1}), Error);
}

TEST(MetricsLog, WritesOneJsonObjectPerLine) {
  const auto path = std::filesystem::temp_directory_path() / "ans_metrics_test" / "m.jsonl";
  std::filesystem::remove_all(path.parent_path());
  {
    MetricsLog log(path);
    log.write(1, {{"loss", 0.5}});
    log.write(2, {{"loss", 0.25}, {"iou", 0.75}});
  }
  std::ifstream in(path);
  std::string line;
  std::vector<nlohmann::json> rows;
  while (std::getline(in, line)) rows.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1]["step"], 2);
  EXPECT_DOUBLE_EQ(rows[1]["iou"].get<double>(), 0.75);
  std::filesystem::remove_all(path.parent_path());
}

}  // namespace
}  // namespace ans::trainer
