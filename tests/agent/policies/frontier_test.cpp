#include "agent/policies/frontier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"

namespace ans::policies {
namespace {

nav::GridSpec spec40() {
  nav::GridSpec s;
  s.width = s.height = 40;
  return s;
}

void fill_box(nav::Grid<float>& g, int x0, int y0, int x1, int y1, float v) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) g.at(x, y) = v;
}

// In open space the geodesic distance is the straight-line one.
nav::Grid<float> euclidean_from(const nav::GridSpec& s, int ax, int ay) {
  nav::Grid<float> d(s);
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) d.at(x, y) = static_cast<float>(std::hypot(x - ax, y - ay) * s.cell_m);
  return d;
}

TEST(FrontierFinder, BoundaryOfAnExploredBoxIsOneCluster) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 10, 10, 20, 20, 1.0f);
  FrontierFinder f;
  const auto& clusters = f.find(obstacle, explored);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].cells, 36);  // the ring of a 10 x 10 box
  EXPECT_NEAR(clusters[0].centroid.x(), 14.5, 1e-9);
  EXPECT_EQ(f.labels()[static_cast<size_t>(obstacle.spec.index(10, 15))], 1);
  EXPECT_EQ(f.labels()[static_cast<size_t>(obstacle.spec.index(15, 15))], 0);
}

TEST(FrontierFinder, WalledRoomHasNoFrontier) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 10, 10, 20, 20, 1.0f);
  fill_box(obstacle, 10, 10, 20, 20, 1.0f);
  fill_box(obstacle, 11, 11, 19, 19, 0.0f);  // walls on the ring, free inside
  FrontierFinder f;
  EXPECT_TRUE(f.find(obstacle, explored).empty());
  Eigen::Vector2i cell;
  float d;
  EXPECT_FALSE(f.closest(cell, d));
}

TEST(FrontierFinder, TinyHolesAreIgnoredAsGoals) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 0, 0, 40, 40, 1.0f);
  explored.at(20, 20) = 0.0f;  // one unseen cell between rays
  FrontierFinder f;
  const nav::Grid<float> dist = euclidean_from(spec40(), 5, 5);
  const auto& clusters = f.find(obstacle, explored, dist.data);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].cells, 4);
  Eigen::Vector2i cell;
  float d;
  EXPECT_FALSE(f.closest(cell, d));
}

TEST(FrontierFinder, PicksTheGeodesicallyClosestFrontierCell) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 0, 0, 40, 20, 1.0f);  // the south half seen: the frontier is the row y = 19
  FrontierFinder f;
  nav::Grid<float> dist = euclidean_from(spec40(), 30, 5);
  f.find(obstacle, explored, dist.data);
  Eigen::Vector2i cell;
  float d;
  ASSERT_TRUE(f.closest(cell, d));
  EXPECT_EQ(cell, Eigen::Vector2i(30, 19));
  EXPECT_NEAR(d, 14 * 0.05, 1e-5);
  // Unreachable cells (inf) are never chosen: block the east part. Frontier cells just inside it are reached
  // through a reachable neighbour (reach_cells), which becomes the goal.
  for (int y = 0; y < 40; ++y)
    for (int x = 25; x < 40; ++x) dist.at(x, y) = std::numeric_limits<float>::infinity();
  f.find(obstacle, explored, dist.data);
  ASSERT_TRUE(f.closest(cell, d));
  EXPECT_LT(cell.x(), 25);
  EXPECT_GE(cell.x(), 25 - f.config().reach_cells);
  EXPECT_NEAR(d, dist.at(cell.x(), cell.y()), 1e-6);
  // Without the reach, the nearest reachable frontier cell is on the row itself.
  FrontierConfig strict;
  strict.reach_cells = 0;
  FrontierFinder g(strict);
  g.find(obstacle, explored, dist.data);
  ASSERT_TRUE(g.closest(cell, d));
  EXPECT_EQ(cell, Eigen::Vector2i(24, 19));
}

TEST(FrontierFinder, PrefersFrontiersBeyondTheMinimumGoalDistance) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 0, 0, 40, 20, 1.0f);
  FrontierConfig config;
  config.min_goal_distance_m = 0.5;  // 10 cells
  FrontierFinder f(config);
  const nav::Grid<float> dist = euclidean_from(spec40(), 20, 17);  // 2 cells below the frontier row
  f.find(obstacle, explored, dist.data);
  Eigen::Vector2i cell;
  float d;
  ASSERT_TRUE(f.closest(cell, d));
  EXPECT_GE(d, 0.5f);
  EXPECT_LT(d, 0.5f + 0.05f);
  EXPECT_EQ(cell.y(), 19);
}

TEST(FrontierFinder, ObstaclesAreNotFrontiers) {
  nav::Grid<float> obstacle(spec40(), 0.0f), explored(spec40(), 0.0f);
  fill_box(explored, 0, 0, 40, 20, 1.0f);
  fill_box(obstacle, 0, 19, 20, 20, 1.0f);  // the west half of the frontier row is a wall
  FrontierFinder f;
  const auto& clusters = f.find(obstacle, explored);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].cells, 20);
}

TEST(FrontierFinder, RejectsMismatchedMapsAndBadConfig) {
  nav::GridSpec small = spec40();
  small.width = 20;
  nav::Grid<float> a(spec40(), 0.0f), b(small, 0.0f);
  FrontierFinder f;
  EXPECT_THROW(f.find(a, b), ans::Error);
  FrontierConfig bad;
  bad.min_cluster_cells = 0;
  EXPECT_THROW(FrontierFinder{bad}, ans::Error);
}

}  // namespace
}  // namespace ans::policies
