#include "server/nav/fast_marching.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

namespace ans::nav {
namespace {

GridSpec grid(int w, int h) {
  GridSpec s;
  s.width = w;
  s.height = h;
  return s;
}

double max_relative_error(const FastMarching& fm, const Eigen::Vector2d& src, double min_dist) {
  double worst = 0;
  const GridSpec& s = fm.spec();
  for (int iy = 0; iy < s.height; ++iy) {
    for (int ix = 0; ix < s.width; ++ix) {
      const double e = (s.center_of(ix, iy) - src).norm();
      if (e < min_dist) continue;
      worst = std::max(worst, std::abs(fm.at(ix, iy) - e) / e);
    }
  }
  return worst;
}

TEST(FastMarching, OpenSpaceMatchesEuclidean) {
  const GridSpec s = grid(200, 200);
  const std::vector<uint8_t> free(static_cast<size_t>(s.size()), 1);
  const Eigen::Vector2d src(5.01, 4.98);
  FastMarching fm;
  fm.start(s, free);
  fm.add_source_point(src);
  fm.run();
  EXPECT_LT(max_relative_error(fm, src, 0.5), 0.02);  // second order
  fm.second_order = false;
  fm.start(s, free);
  fm.add_source_point(src);
  fm.run();
  const double first = max_relative_error(fm, src, 0.5);
  EXPECT_LT(first, 0.08);
  EXPECT_GT(first, 0.02);  // first order is measurably worse on diagonals: the second-order path is really used
}

TEST(FastMarching, DetourAroundAWallHasTheAnalyticLength) {
  const GridSpec s = grid(200, 200);  // 10 m x 10 m
  std::vector<uint8_t> mask(static_cast<size_t>(s.size()), 1);
  for (int iy = 0; iy < 140; ++iy) mask[static_cast<size_t>(s.index(100, iy))] = 0;  // x in [5, 5.05), y < 7
  FastMarching fm;
  const Eigen::Vector2d a(3.0, 3.0), b(7.0, 3.0);
  const double d = geodesic_distance(fm, s, mask, a, b);
  const double expected = (Eigen::Vector2d(5.0, 7.0) - a).norm() + 0.05 + (b - Eigen::Vector2d(5.05, 7.0)).norm();
  EXPECT_NEAR(d, expected, 0.02 * expected);
  EXPECT_GT(d, expected - 0.05);  // never shorter than the true shortest path (beyond discretisation)
}

TEST(FastMarching, UnreachableAndBlockedCellsAreInfinite) {
  const GridSpec s = grid(50, 50);
  std::vector<uint8_t> mask(static_cast<size_t>(s.size()), 1);
  for (int i = 0; i < 50; ++i) mask[static_cast<size_t>(s.index(25, i))] = 0;  // a full wall
  FastMarching fm;
  fm.start(s, mask);
  fm.add_source_cell(5, 5);
  fm.run();
  EXPECT_EQ(fm.at(5, 5), 0.0f);
  EXPECT_TRUE(std::isinf(fm.at(25, 10)));
  EXPECT_TRUE(std::isinf(fm.at(40, 10)));
  EXPECT_TRUE(std::isinf(fm.at(-1, 0)));
  EXPECT_TRUE(std::isinf(geodesic_distance(fm, s, mask, {0.5, 0.5}, {2.0, 0.5})));
  EXPECT_THROW(fm.start(s, std::span<const uint8_t>(mask.data(), 10)), Error);
}

TEST(FastMarching, EarlyStopAndReuseGiveTheSameDistances) {
  const GridSpec s = grid(120, 80);
  std::vector<uint8_t> mask(static_cast<size_t>(s.size()), 1);
  for (int iy = 10; iy < 80; ++iy) mask[static_cast<size_t>(s.index(60, iy))] = 0;
  FastMarching fm;
  fm.start(s, mask);
  fm.add_source_cell(10, 40);
  fm.add_source_cell(110, 70);  // two sources: the nearer one wins
  fm.run();
  const std::vector<float> full = fm.distances();
  const float* storage = fm.distances().data();
  EXPECT_NEAR(fm.at(100, 70), 0.5f, 1e-4);
  const int64_t stop = s.index(70, 20);
  fm.start(s, mask);
  fm.add_source_cell(10, 40);
  fm.add_source_cell(110, 70);
  fm.run(stop);
  EXPECT_EQ(fm.distances().data(), storage);  // the workspace was reused, not reallocated
  EXPECT_EQ(fm.distances()[static_cast<size_t>(stop)], full[static_cast<size_t>(stop)]);
  for (size_t i = 0; i < full.size(); ++i) {
    if (full[i] < full[static_cast<size_t>(stop)]) {
      ASSERT_EQ(fm.distances()[i], full[i]);
    }
  }
}

}  // namespace
}  // namespace ans::nav
