#include "server/sim/collision.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace ans::sim {

CollisionMap::CollisionMap(const nav::Grid<uint8_t>& navigable, double substep_m)
    : spec_(navigable.spec), navigable_(navigable), substep_m_(substep_m) {
  require(spec_.width > 0 && spec_.height > 0, "collision map: the navigable grid is empty");
  require(substep_m > 0.0 && substep_m <= spec_.cell_m, "collision map: substep_m must be in (0, cell_m]");
  // Distances between cell centres: inside cells to the nearest blocked cell and vice versa; the boundary lies
  // half a cell from either centre, so subtract 0.5 cell to put the zero level on the cell border.
  const int w = spec_.width, h = spec_.height;
  cv::Mat inside(h, w, CV_8U), outside(h, w, CV_8U);
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix) {
      const bool free = navigable.at(ix, iy) != 0;
      inside.at<uint8_t>(iy, ix) = free ? 255 : 0;
      outside.at<uint8_t>(iy, ix) = free ? 0 : 255;
    }
  // Pad so the grid border counts as blocked (the robot never leaves the grid).
  cv::Mat inside_padded;
  cv::copyMakeBorder(inside, inside_padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::Mat d_in, d_out;
  cv::distanceTransform(inside_padded, d_in, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(outside, d_out, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  sdf_m_.resize(static_cast<size_t>(spec_.size()));
  const bool any_blocked = cv::countNonZero(outside) > 0;
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix) {
      const float cell = static_cast<float>(spec_.cell_m);
      float v;
      if (navigable.at(ix, iy) != 0) {
        v = (d_in.at<float>(iy + 1, ix + 1) - 0.5f) * cell;
      } else {
        // With no free cell at all distanceTransform returns huge values; any value < 0 is right then.
        v = any_blocked ? -(std::min(d_out.at<float>(iy, ix), 1e6f) - 0.5f) * cell : -cell;
      }
      sdf_m_[static_cast<size_t>(spec_.index(ix, iy))] = v;
    }
}

bool CollisionMap::navigable(double x, double y) const {
  const Eigen::Vector2i c = spec_.cell_of(x, y);
  return spec_.contains(c.x(), c.y()) && navigable_.at(c.x(), c.y()) != 0;
}

bool CollisionMap::free(double x, double y) const { return signed_distance(x, y) >= 0.0; }

double CollisionMap::sdf_at_cell(int ix, int iy) const {
  ix = std::clamp(ix, 0, spec_.width - 1);
  iy = std::clamp(iy, 0, spec_.height - 1);
  return sdf_m_[static_cast<size_t>(spec_.index(ix, iy))];
}

double CollisionMap::signed_distance(double x, double y) const {
  const double fx = (x - spec_.origin.x()) / spec_.cell_m - 0.5;
  const double fy = (y - spec_.origin.y()) / spec_.cell_m - 0.5;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  const double ax = fx - x0, ay = fy - y0;
  const double a = sdf_at_cell(x0, y0), b = sdf_at_cell(x0 + 1, y0);
  const double c = sdf_at_cell(x0, y0 + 1), d = sdf_at_cell(x0 + 1, y0 + 1);
  return (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
}

Eigen::Vector2d CollisionMap::normal(double x, double y) const {
  // Central differences over one cell: smooth enough to see a rasterised wall's true direction.
  const double e = spec_.cell_m;
  Eigen::Vector2d g(signed_distance(x + e, y) - signed_distance(x - e, y),
                    signed_distance(x, y + e) - signed_distance(x, y - e));
  const double n = g.norm();
  return n > 1e-12 ? Eigen::Vector2d(g / n) : Eigen::Vector2d::Zero();
}

SlideResult CollisionMap::slide(const Eigen::Vector2d& from, const Eigen::Vector2d& displacement) const {
  const double length = displacement.norm();
  SlideResult r{from, false};
  if (length > 0.0) {
    const int steps = std::max(1, static_cast<int>(std::ceil(length / substep_m_)));
    const Eigen::Vector2d step = displacement / steps;
    Eigen::Vector2d p = from;
    for (int i = 0; i < steps; ++i) {
      Eigen::Vector2d q = p + step;
      if (signed_distance(q.x(), q.y()) < kContactMarginM) {
        // In contact: project back onto the smooth boundary (the signed distance's zero level set), which keeps
        // the substep's tangential component and drops the part pushing into the wall.
        for (int k = 0; k < 4; ++k) {
          const double d = signed_distance(q.x(), q.y());
          if (d >= kContactMarginM) break;
          q += (kContactMarginM - d) * normal(q.x(), q.y());
        }
        // Near a concave corner the projection may fail or push backwards: then this substep is lost.
        if (signed_distance(q.x(), q.y()) < 0.0 || (q - p).dot(step) <= 0.0) continue;
      }
      p = q;
    }
    r.position = p;
  }
  const double intended2 = displacement.squaredNorm();
  const double moved2 = (r.position - from).squaredNorm();
  r.collided = moved2 + 1e-5 < intended2;
  return r;
}

}  // namespace ans::sim
