// Golden image: the inline golden scene (textured floor, vertex-coloured wall, a box) rendered from a fixed pose,
// compared with tests/server/render/golden/golden_scene_64x48.png. ANS_UPDATE_GOLDEN=1 rewrites the file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "server/render/renderer.h"
#include "tests/server/render/test_meshes.h"

namespace ans::render {
namespace {

constexpr int kTolerance = 3;             // per channel, levels
constexpr double kMaxDifferingShare = 0.01;  // share of pixels allowed beyond the tolerance (edge pixels)

TEST(RendererGolden, MatchesCommittedImage) {
  const auto scene = RenderScene::build(testing::golden_scene());
  CameraConfig cam;
  cam.width = 64;
  cam.height = 48;
  cam.pitch_deg = -15.0;
  const Renderer renderer(cam, 2);
  const View view(scene.get(), Pose2{3.6, 0.4, deg2rad(150.0)}, 0.0);
  FrameBatch out;
  renderer.render(std::span(&view, 1), out);

  cv::Mat rgb(cam.height, cam.width, CV_8UC3, out.rgb(0).data()), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::filesystem::path file = std::filesystem::path(ANS_RENDER_GOLDEN_DIR) / "golden_scene_64x48.png";
  const char* update = std::getenv("ANS_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    ASSERT_TRUE(cv::imwrite(file.string(), bgr)) << file;
    GTEST_SKIP() << "rewrote " << file;
  }
  const cv::Mat expect = cv::imread(file.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(expect.empty()) << "missing " << file << " (run with ANS_UPDATE_GOLDEN=1 to create it)";
  ASSERT_EQ(expect.size(), bgr.size());
  int differing = 0;
  for (int r = 0; r < bgr.rows; ++r)
    for (int c = 0; c < bgr.cols; ++c) {
      const cv::Vec3b a = bgr.at<cv::Vec3b>(r, c), b = expect.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k)
        if (std::abs(a[k] - b[k]) > kTolerance) {
          ++differing;
          break;
        }
    }
  EXPECT_LE(differing, kMaxDifferingShare * bgr.total()) << differing << " pixels differ from " << file;
}

}  // namespace
}  // namespace ans::render
