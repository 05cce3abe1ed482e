// report.html is self-contained and renders in headless Chromium (screenshot checked with OpenCV).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calib/diagnose.h"
#include "calib/metrics.h"
#include "calib/report.h"
#include "common/files.h"
#include "tests/calib/synthetic.h"

using namespace ans;
using namespace ans::calib;

namespace {
std::string make_report() {
  const auto like = synth::make_like({{"floor", true, {"carpet", "tile"}}, {"volts", false, {}, 12, 0.5}}, 8, 100, 4);
  motion::MotionModel truth = motion::MotionModel::builtin("locobot");
  truth.effects.push_back(motion::Effect::from_json(nlohmann::json::parse(
      R"({"effect":"slip","depends_on":"floor","levels":["carpet","tile"],"values":[[-0.05],[0]]})")));
  const auto log = simulate(truth, like, 5);
  const auto held = synth::heldout_split(log, 0.5);
  DiagnoseOptions opt;
  opt.max_effects = 1;
  const auto d = diagnose(motion::MotionModel::builtin("locobot"), log, held, opt);
  const auto j = d.to_json();
  const auto set = make_step_set(log, held);
  const auto c0 = compare_metrics(motion::MotionModel::builtin("locobot").bind(log.schema), set);
  const auto c1 = compare_metrics(d.fitted.bind(log.schema), set);
  ReportInput in;
  in.title = "test report";
  in.summary = d.conclusion;
  in.compare = &c0;
  in.compare_fitted = &c1;
  in.diagnosis = &j;
  Trajectory t{"measured", {}};
  for (int r = 0; r < 101; ++r) t.poses.push_back(log.rows[static_cast<size_t>(r)].T_world_robot);
  in.trajectories = {t};
  return report_html(in);
}
}  // namespace

TEST(Report, IsSelfContainedWithThePlots) {
  const std::string html = make_report();
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);  // nothing loaded from outside
  EXPECT_NE(html.find("Model ladder"), std::string::npos);
  EXPECT_NE(html.find("residual vs floor"), std::string::npos);
  EXPECT_NE(html.find("residual vs volts"), std::string::npos);
  EXPECT_NE(html.find("translation error vs segment length"), std::string::npos);
  EXPECT_NE(html.find("trajectory"), std::string::npos);
  // Why the channel: the three channels' gains and the per-level signature plot.
  EXPECT_NE(html.find("Why this channel"), std::string::npos);
  EXPECT_NE(html.find("residual signature per level"), std::string::npos);
  EXPECT_NE(html.find("<td>unseen</td>"), std::string::npos);
}

TEST(Report, RendersInHeadlessChromium) {
  const char* candidates[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser"};
  std::string chromium;
  for (const char* c : candidates)
    if (std::filesystem::exists(c)) chromium = c;
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it); skipping the render check";
  const auto dir = std::filesystem::temp_directory_path() / "ans_calib_report_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "profile");
  write_text_file(dir / "report.html", make_report());
  const std::string png = (dir / "shot.png").string();
  const std::string cmd = chromium + " --headless --no-sandbox --disable-gpu --disable-background-networking "
                          "--disable-component-update --disable-sync --no-first-run --user-data-dir=" +
                          (dir / "profile").string() + " --screenshot=" + png + " --window-size=1200,2000 file://" +
                          (dir / "report.html").string() + " > " + (dir / "chromium.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text_file(dir / "chromium.log");
  const cv::Mat img = cv::imread(png, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty()) << "no screenshot";
  EXPECT_EQ(img.cols, 1200);
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0], 10.0) << "the screenshot is blank";
  // Dark pixels (text, axes, lines) cover a real share of the page.
  EXPECT_GT(cv::countNonZero(img < 128), 2000);
  std::filesystem::remove_all(dir);
}
