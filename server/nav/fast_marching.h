#pragma once
// Fast Marching Method: the Eikonal equation |grad T| = 1 on a top-down grid with a traversable mask (unit speed,
// 4-neighbour upwind stencil, second order where two known cells line up, first order otherwise), heap-ordered
// like Dijkstra. Distances are metres; untraversable or unreached cells are +inf.
//
// Use: start(spec, mask) -> add sources -> run() -> read. A FastMarching object is a workspace: reuse it and no
// memory is allocated after the first grid of a given size. Not thread-safe; use one per thread/environment.
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "server/nav/grid.h"

namespace ans::nav {

class FastMarching {
 public:
  static constexpr float kInf = std::numeric_limits<float>::infinity();

  bool second_order = true;

  // traversable: spec.size() values, nonzero = traversable. The span must stay valid until run() returns.
  void start(const GridSpec& spec, std::span<const uint8_t> traversable);
  // A source cell with an initial distance (ignored if untraversable or outside).
  void add_source_cell(int ix, int iy, float distance_m = 0.0f);
  // A source at a world point: the cells around it (3x3, and those within kSourceRadiusCells in plain view) start
  // at their exact Euclidean distance.
  void add_source_point(const Eigen::Vector2d& xy);
  static constexpr double kSourceRadiusCells = 3.0;
  // Relative decrease past which run_toward() takes a fixed cell again (smaller: closer to run(), more cells taken
  // again; 1e-6 with weight 1 takes 5x the cells of the plain march).
  static constexpr float kReopenTolerance = 1e-3f;
  // Marches until every reachable cell is final, or until cell `stop_at` (an index, -1 = none) is final; in the
  // latter case every cell with a distance below the stop cell's is final too.
  void run(int64_t stop_at = -1);
  // Marches on until every cell with a distance up to max_distance_m is final (the rest are not); a later call with a
  // larger bound continues the same march.
  void run_until(float max_distance_m);
  // A march to one far cell (A*-ordered, as a heuristic-guided Fast Marching): cells are taken in order of distance +
  // weight x straight-line distance to `target`, so a march to a target T metres away visits a band around the path
  // instead of the disk of radius T. Goes on past the target until every cell of key <= T + margin_m is final, so the
  // cells within margin_m of the target that lie below its distance are final too. A cell taken before one of its
  // upwind neighbours (whose key was larger) got a first-order value, too large; it is taken again when that
  // neighbour lowers it by more than kReopenTolerance (label correcting), so the values stay close to run()'s: the
  // target's within ~5% and any fixed cell's within ~8% on cluttered random grids, ~3% at the agent on FBE maps
  // (tests/server/nav/fast_marching_test.cpp, tests/agent/planning/guided_plan_test.cpp). weight 0 = run().
  // max_cells >= 0: stop after taking that many more cells; returns false then (call again to go on), true when
  // done (the target and its margin fixed, or every reachable cell fixed).
  bool run_toward(int64_t target, float margin_m, float weight = 1.0f, int64_t max_cells = -1);
  // Whether every reachable cell is fixed (nothing left to march).
  bool done() const { return heap_.empty(); }
  // Repair after the mask changed (the span given to start() holds the new mask): keeps the fixed cells of distance
  // below `level` and drops the rest, then seeds the march from the kept cells' edge; run*() goes on from there. A
  // value depends only on lower values (upwind), so a change at cells of distance >= level leaves those below it as a
  // new march gives them. The caller picks level: the lowest distance a changed cell touched.
  void restart_above(float level);
  // Cells taken off the heap since start() (the march's work).
  int64_t cells_marched() const { return marched_; }

  const GridSpec& spec() const { return spec_; }
  const std::vector<float>& distances() const { return dist_; }
  float at(int ix, int iy) const { return spec_.contains(ix, iy) ? dist_[spec_.index(ix, iy)] : kInf; }
  // Whether the march has fixed cell `index` (its distance is exact); after run(stop_at), every cell below the stop
  // cell's distance is, and the others are not (their distance is only an upper bound, or +inf). After
  // run_toward(), the fixed cells are the band it marched.
  bool is_final(int64_t index) const { return known_[static_cast<size_t>(index)] == kFinal; }
  // Bilinear over the four surrounding cell centres when all are finite, else the best finite neighbour (of the
  // containing cell's 3x3) plus the straight distance to it; +inf when none.
  double at_point(const Eigen::Vector2d& xy) const;

 private:
  void push_or_decrease(int32_t cell, float value);
  int32_t pop();
  // Takes the heap's top, fixes it and updates its neighbours; returns it.
  int32_t step();
  // The heap key of a cell of distance `value`: value + weight_ x its straight distance to the target.
  float key_of(int32_t cell, float value) const;
  float solve(int32_t cell, int ix, int iy) const;
  bool straight_line_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  GridSpec spec_;
  std::span<const uint8_t> mask_;
  std::vector<float> dist_;
  static constexpr uint8_t kFinal = 1, kFixed = 2;  // known_: 0 = far or trial, kFixed = source not yet popped
  std::vector<uint8_t> known_;
  std::vector<int32_t> heap_pos_;  // -1 = not in the heap
  struct Entry {
    float key;
    int32_t cell;
  };
  std::vector<Entry> heap_;        // a binary min-heap on key (the key inline: one cache line per comparison)
  // Cells whose dist_ / known_ were set since start(): the next start() resets only those, so a short march on a
  // large grid costs what it visits, not the grid's size.
  std::vector<int32_t> touched_;
  float weight_ = 0.0f;             // A* weight of run_toward(); 0 = plain Dijkstra order
  float target_x_ = 0.0f, target_y_ = 0.0f;  // its target cell's coordinates, in cells
  int64_t marched_ = 0;
};

// Geodesic (shortest navigable path) distance in metres between two world points on a traversable grid, using
// `ws` as the workspace; +inf when b is unreachable from a. At least |b - a|.
double geodesic_distance(FastMarching& ws, const GridSpec& spec, std::span<const uint8_t> traversable,
                         const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace ans::nav
