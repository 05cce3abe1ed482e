#include "agent/viz/figure.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace ans::viz {

namespace {

cv::Scalar rgb(Rgb c) { return cv::Scalar(c.r, c.g, c.b); }  // the Mat below is RGB

bool any_obstacle_near(const nav::Grid<uint8_t>& g, int ix, int iy) {
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (g.spec.contains(ix + dx, iy + dy) && g.at(ix + dx, iy + dy)) return true;
  return false;
}

// The predicted map's value at a world point (nearest cell), or -1 outside the map.
float sample(const nav::Grid<float>& g, const Pose2& T_map_world, const Eigen::Vector2d& p_world) {
  const Pose2 p = T_map_world * Pose2{p_world.x(), p_world.y(), 0.0};
  const Eigen::Vector2i c = g.spec.cell_of(p.x, p.y);
  return g.spec.contains(c.x(), c.y()) ? g.at(c.x(), c.y()) : -1.0f;
}

}  // namespace

Image render_figure(const FigureInputs& in) {
  require(in.gt_obstacle && in.gt_obstacle->width() > 0, "figure: the ground-truth obstacle grid is required");
  require(in.pixels_per_cell >= 1 && in.pixels_per_cell <= 16, "figure: pixels_per_cell must be in [1, 16]");
  const nav::Grid<uint8_t>& gt = *in.gt_obstacle;
  const nav::GridSpec& s = gt.spec;
  const int k = in.pixels_per_cell;
  Image cells(s.width, s.height, colors::kBackground);
  const Pose2 T_map_world = in.predicted.T_world_map.inverse();
  const float thr = in.predicted.threshold;
  for (int iy = 0; iy < s.height; ++iy)
    for (int ix = 0; ix < s.width; ++ix) {
      const Eigen::Vector2d c = s.center_of(ix, iy);
      const int row = s.height - 1 - iy;  // north up
      const bool obstacle = gt.at(ix, iy) != 0;
      bool explored = in.gt_explored && in.gt_explored->at(ix, iy);
      if (in.predicted.explored) explored = explored || sample(*in.predicted.explored, T_map_world, c) > thr;
      if (obstacle) cells.set(ix, row, colors::kGroundTruthObstacle);
      else if (explored) cells.set(ix, row, colors::kExplored);
      if (in.predicted.obstacle && sample(*in.predicted.obstacle, T_map_world, c) > thr)
        cells.set(ix, row, any_obstacle_near(gt, ix, iy) ? colors::kCorrectObstacle : colors::kFalseObstacle);
    }

  // Scale up, then draw the vector layers with OpenCV (antialiased lines and circles).
  cv::Mat small(s.height, s.width, CV_8UC3, cells.rgb.data());
  cv::Mat big;
  cv::resize(small, big, cv::Size(s.width * k, s.height * k), 0, 0, cv::INTER_NEAREST);
  auto px = [&](double x, double y) {
    return cv::Point2d((x - s.origin.x()) / s.cell_m * k, (s.height - (y - s.origin.y()) / s.cell_m) * k);
  };
  auto polyline = [&](std::span<const Pose2> poses, Rgb color) {
    for (size_t i = 1; i < poses.size(); ++i)
      cv::line(big, px(poses[i - 1].x, poses[i - 1].y), px(poses[i].x, poses[i].y), rgb(color), std::max(1, k / 2),
               cv::LINE_AA);
  };
  polyline(in.estimated_trajectory, colors::kEstimatedTrajectory);
  polyline(in.true_trajectory, colors::kTrueTrajectory);
  for (const Eigen::Vector2d& g : in.goals)
    cv::circle(big, px(g.x(), g.y()), 3 * k, rgb(colors::kGoal), std::max(1, k / 2), cv::LINE_AA);
  if (!in.true_trajectory.empty()) {
    const Pose2& p = in.true_trajectory.back();
    const double len = 0.3;  // metres
    cv::arrowedLine(big, px(p.x, p.y), px(p.x + len * std::cos(p.theta), p.y + len * std::sin(p.theta)),
                    rgb(colors::kTrueTrajectory), std::max(1, k / 2) + 1, cv::LINE_AA, 0, 0.4);
  }
  Image out(big.cols, big.rows);
  for (int y = 0; y < big.rows; ++y)
    std::copy_n(big.ptr<uint8_t>(y), size_t(big.cols) * 3, &out.rgb[size_t(y) * big.cols * 3]);
  return out;
}

}  // namespace ans::viz
