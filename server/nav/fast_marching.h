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
  // Marches until every reachable cell is final, or until cell `stop_at` (an index, -1 = none) is final; in the
  // latter case every cell with a distance below the stop cell's is final too.
  void run(int64_t stop_at = -1);

  const GridSpec& spec() const { return spec_; }
  const std::vector<float>& distances() const { return dist_; }
  float at(int ix, int iy) const { return spec_.contains(ix, iy) ? dist_[spec_.index(ix, iy)] : kInf; }
  // Whether the march has fixed cell `index` (its distance is exact); after run(stop_at), every cell below the stop
  // cell's distance is, and the others are not (their distance is only an upper bound, or +inf).
  bool is_final(int64_t index) const { return known_[static_cast<size_t>(index)] == kFinal; }
  // Bilinear over the four surrounding cell centres when all are finite, else the best finite neighbour (of the
  // containing cell's 3x3) plus the straight distance to it; +inf when none.
  double at_point(const Eigen::Vector2d& xy) const;

 private:
  void push_or_decrease(int32_t cell, float value);
  int32_t pop();
  float solve(int32_t cell, int ix, int iy) const;
  bool straight_line_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  GridSpec spec_;
  std::span<const uint8_t> mask_;
  std::vector<float> dist_;
  static constexpr uint8_t kFinal = 1, kFixed = 2;  // known_: 0 = far or trial, kFixed = source not yet popped
  std::vector<uint8_t> known_;
  std::vector<int32_t> heap_pos_;  // -1 = not in the heap
  std::vector<int32_t> heap_;      // cell ids, a binary min-heap on dist_
};

// Geodesic (shortest navigable path) distance in metres between two world points on a traversable grid, using
// `ws` as the workspace; +inf when b is unreachable from a. At least |b - a|.
double geodesic_distance(FastMarching& ws, const GridSpec& spec, std::span<const uint8_t> traversable,
                         const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace ans::nav
