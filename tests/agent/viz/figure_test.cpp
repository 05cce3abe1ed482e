#include "agent/viz/figure.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace ans::viz {
namespace {

nav::GridSpec spec20() {
  nav::GridSpec s;
  s.width = s.height = 20;
  s.cell_m = 0.1;
  return s;
}

// The picture pixel at the centre of grid cell (ix, iy) (north up).
Rgb cell_pixel(const Image& im, int ix, int iy, int k, int height) {
  return im.at(ix * k + k / 2, (height - 1 - iy) * k + k / 2);
}

TEST(Figure, ColoursGroundTruthPredictionAndExplored) {
  nav::Grid<uint8_t> gt(spec20(), 0);
  gt.at(5, 5) = 1;
  gt.at(15, 15) = 1;
  nav::Grid<float> obstacle(spec20(), 0.0f), explored(spec20(), 0.0f);
  obstacle.at(5, 5) = 1.0f;   // correct
  obstacle.at(10, 2) = 1.0f;  // false positive
  explored.at(8, 8) = 1.0f;
  FigureInputs in;
  in.gt_obstacle = &gt;
  in.predicted = {&obstacle, &explored, Pose2{}, 0.5f};
  in.pixels_per_cell = 4;
  const Image im = render_figure(in);
  ASSERT_EQ(im.width, 80);
  EXPECT_EQ(cell_pixel(im, 5, 5, 4, 20), colors::kCorrectObstacle);
  EXPECT_EQ(cell_pixel(im, 10, 2, 4, 20), colors::kFalseObstacle);
  EXPECT_EQ(cell_pixel(im, 15, 15, 4, 20), colors::kGroundTruthObstacle);
  EXPECT_EQ(cell_pixel(im, 8, 8, 4, 20), colors::kExplored);
  EXPECT_EQ(cell_pixel(im, 1, 18, 4, 20), colors::kBackground);
}

TEST(Figure, PredictedMapIsPlacedByItsWorldPose) {
  nav::Grid<uint8_t> gt(spec20(), 0);
  // The map frame is rotated +90 deg and shifted: map cell (3, 0) centre (0.35, 0.05) -> world (1.95, 1.35).
  nav::Grid<float> obstacle(spec20(), 0.0f);
  obstacle.at(3, 0) = 1.0f;
  FigureInputs in;
  in.gt_obstacle = &gt;
  in.predicted.obstacle = &obstacle;
  in.predicted.T_world_map = Pose2{2.0, 1.0, kPi / 2};
  in.pixels_per_cell = 2;
  const Image im = render_figure(in);
  EXPECT_EQ(cell_pixel(im, 19, 13, 2, 20), colors::kFalseObstacle);
}

TEST(Figure, DrawsTrajectoryAndGoals) {
  nav::Grid<uint8_t> gt(spec20(), 0);
  const Pose2 traj[] = {{0.2, 0.2, 0.0}, {1.0, 0.2, 0.0}, {1.0, 1.0, kPi / 2}};
  const Eigen::Vector2d goals[] = {{1.5, 1.5}};
  FigureInputs in;
  in.gt_obstacle = &gt;
  in.true_trajectory = traj;
  in.goals = goals;
  in.pixels_per_cell = 4;
  const Image im = render_figure(in);
  int red = 0, blue = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const Rgb c = im.at(x, y);
      red += c.r > 150 && c.g < 80 && c.b < 80;
      blue += c.b > 180 && c.r < 100;
    }
  EXPECT_GT(red, 40);
  EXPECT_GT(blue, 20);
  // On the first segment: world (0.6, 0.2) is pixel (24, 72) with north up; the antialiased line covers it.
  const Rgb on_line = im.at(24, 72).g < im.at(24, 71).g ? im.at(24, 72) : im.at(24, 71);
  EXPECT_GT(on_line.r, 150);
  EXPECT_LT(on_line.g, 100);
}

TEST(Figure, RequiresGroundTruth) { EXPECT_THROW(render_figure(FigureInputs{}), ans::Error); }

}  // namespace
}  // namespace ans::viz
