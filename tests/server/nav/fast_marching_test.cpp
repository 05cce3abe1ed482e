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

// A room-like grid: random wall segments with gaps, so paths bend around corners (where a guided order fixes cells
// before their upwind neighbours).
std::vector<uint8_t> cluttered(const GridSpec& s, std::uint32_t seed) {
  std::vector<uint8_t> mask(static_cast<size_t>(s.size()), 1);
  std::uint32_t x = seed;
  const auto next = [&](int n) {
    x = x * 1664525u + 1013904223u;
    return static_cast<int>((x >> 8) % static_cast<std::uint32_t>(n));
  };
  for (int k = 0; k < 40; ++k) {
    const int x0 = next(s.width), y0 = next(s.height), len = 10 + next(40);
    const bool horizontal = next(2) == 0;
    for (int t = 0; t < len; ++t) {
      const int ix = horizontal ? x0 + t : x0, iy = horizontal ? y0 : y0 + t;
      if (s.contains(ix, iy)) mask[static_cast<size_t>(s.index(ix, iy))] = 0;
    }
  }
  return mask;
}

TEST(FastMarching, AGuidedMarchAgreesWithThePlainOneAndTakesFewerCells) {
  const GridSpec s = grid(240, 240);
  int compared = 0;
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    std::vector<uint8_t> mask = cluttered(s, seed);
    const int gx = 20 + static_cast<int>(seed) * 3, gy = 30, ax = 200, ay = 190 - static_cast<int>(seed) * 5;
    mask[static_cast<size_t>(s.index(gx, gy))] = mask[static_cast<size_t>(s.index(ax, ay))] = 1;
    const int64_t target = s.index(ax, ay);
    FastMarching plain, guided;
    plain.start(s, mask);
    plain.add_source_cell(gx, gy);
    plain.run(target);
    const float margin = 0.35f;
    guided.start(s, mask);
    guided.add_source_cell(gx, gy);
    ASSERT_TRUE(guided.run_toward(target, margin, 0.7f));
    const float T = plain.distances()[static_cast<size_t>(target)];
    if (!(T < FastMarching::kInf)) {
      EXPECT_FALSE(guided.distances()[static_cast<size_t>(target)] < FastMarching::kInf) << "seed " << seed;
      continue;
    }
    ++compared;
    EXPECT_LT(guided.cells_marched(), plain.cells_marched() * 3 / 4) << "seed " << seed;
    // Fixed cells carry values close to the plain ones: mostly above (a first-order value kept), never much below.
    for (int64_t k = 0; k < s.size(); ++k) {
      const float p = plain.distances()[static_cast<size_t>(k)];
      if (!guided.is_final(k) || !plain.is_final(k) || p < 0.5f) continue;
      const float q = guided.distances()[static_cast<size_t>(k)];
      ASSERT_GE(q, p * (1.0f - 1e-2f)) << "seed " << seed << " cell " << k;
      ASSERT_LE(q, p * 1.08f) << "seed " << seed << " cell " << k;
    }
    EXPECT_NEAR(guided.distances()[static_cast<size_t>(target)], T, 0.05f * T) << "seed " << seed;
    // The cells around the target below its distance, which a planner reads, are fixed.
    for (int dy = -5; dy <= 5; ++dy)
      for (int dx = -5; dx <= 5; ++dx) {
        const int64_t k = s.index(ax + dx, ay + dy);
        if (std::hypot(dx, dy) * s.cell_m * 0.7 + 1e-6 > margin) continue;
        if (plain.distances()[static_cast<size_t>(k)] < T) {
          EXPECT_TRUE(guided.is_final(k)) << "seed " << seed;
        }
      }
  }
  EXPECT_GE(compared, 8);  // most layouts connect the two corners
}

TEST(FastMarching, AGuidedMarchWithABudgetStopsAndGoesOnToTheSameResult) {
  const GridSpec s = grid(200, 200);
  const std::vector<uint8_t> mask = cluttered(s, 5);
  const int64_t target = s.index(180, 170);
  FastMarching whole, parts;
  for (FastMarching* fm : {&whole, &parts}) {
    fm->start(s, mask);
    fm->add_source_cell(15, 20);
  }
  ASSERT_TRUE(whole.run_toward(target, 0.3f, 0.7f));
  int calls = 1;
  while (!parts.run_toward(target, 0.3f, 0.7f, 500)) ++calls;
  EXPECT_GT(calls, 3);
  EXPECT_EQ(parts.cells_marched(), whole.cells_marched());
  EXPECT_EQ(parts.distances(), whole.distances());
  EXPECT_THROW(parts.run_toward(s.index(10, 10), 0.3f, 0.7f), Error);  // another target mid-march
  // start() resets only what the march touched: a new march on the same workspace is a fresh one.
  parts.start(s, mask);
  parts.add_source_cell(15, 20);
  parts.run();
  whole.start(s, mask);
  whole.add_source_cell(15, 20);
  whole.run();
  FastMarching fresh;
  fresh.start(s, mask);
  fresh.add_source_cell(15, 20);
  fresh.run();
  EXPECT_EQ(parts.distances(), fresh.distances());
  EXPECT_EQ(whole.distances(), fresh.distances());
}

// A repair (restart_above the lowest distance a changed cell touched) gives what a new march gives: exactly for the
// plain march, on cells blocked and freed far from and near to the source.
TEST(FastMarching, ARepairAboveTheChangedLevelEqualsANewMarch) {
  const GridSpec s = grid(160, 160);
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    std::vector<uint8_t> mask = cluttered(s, seed);
    mask[static_cast<size_t>(s.index(20, 20))] = 1;
    FastMarching repaired, fresh;
    repaired.start(s, mask);
    repaired.add_source_cell(20, 20);
    repaired.run();
    // Block a segment and free another one, both away from the source.
    std::vector<int64_t> changed;
    for (int t = 0; t < 15; ++t) {
      changed.push_back(s.index(60 + t, 90));
      changed.push_back(s.index(120, 40 + t));
    }
    float level = FastMarching::kInf;
    for (const int64_t k : changed) {
      const size_t i = static_cast<size_t>(k);
      if (mask[i]) {
        if (repaired.is_final(k)) level = std::min(level, repaired.distances()[i]);
      } else {
        for (const int64_t m : {k - 1, k + 1, k - s.width, k + s.width})
          if (repaired.is_final(m)) level = std::min(level, repaired.distances()[static_cast<size_t>(m)]);
      }
      mask[i] = mask[i] ? 0 : 1;
    }
    ASSERT_LT(level, FastMarching::kInf);
    repaired.restart_above(level);  // the span still points at `mask`, now changed
    repaired.run();
    fresh.start(s, mask);
    fresh.add_source_cell(20, 20);
    fresh.run();
    EXPECT_LT(repaired.cells_marched(), fresh.cells_marched()) << "seed " << seed;
    for (int64_t k = 0; k < s.size(); ++k)
      ASSERT_EQ(repaired.distances()[static_cast<size_t>(k)], fresh.distances()[static_cast<size_t>(k)])
          << "seed " << seed << " cell " << k;
  }
}

TEST(FastMarching, RunUntilFixesEveryCellUpToTheBoundAndGoesOn) {
  const GridSpec s = grid(100, 100);
  const std::vector<uint8_t> mask = cluttered(s, 9);
  FastMarching full, bounded;
  full.start(s, mask);
  full.add_source_cell(50, 50);
  full.run();
  bounded.start(s, mask);
  bounded.add_source_cell(50, 50);
  bounded.run_until(1.0f);
  for (int64_t k = 0; k < s.size(); ++k) {
    const float d = full.distances()[static_cast<size_t>(k)];
    EXPECT_EQ(bounded.is_final(k), d <= 1.0f) << k;
    if (d <= 1.0f) {
      EXPECT_EQ(bounded.distances()[static_cast<size_t>(k)], d);
    }
  }
  bounded.run_until(FastMarching::kInf);
  EXPECT_EQ(bounded.distances(), full.distances());
}

}  // namespace
}  // namespace ans::nav
