#pragma once
// Top-down grids over the floor plane, shared by ground truth (server/nav), mapping and planning (agent/).
// Cell (ix, iy) covers world [origin.x + ix*cell_m, +cell_m) x [origin.y + iy*cell_m, +cell_m); iy grows north (+y).
// Storage is row-major by iy: data[iy * width + ix]. Pictures flip rows when they are written.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace ans::nav {

struct GridSpec {
  double cell_m = 0.05;             // 5 cm, as the paper
  Eigen::Vector2d origin{0.0, 0.0};  // world xy of cell (0,0)'s lower-left corner
  int width = 0, height = 0;

  bool contains(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width && iy < height; }
  int64_t index(int ix, int iy) const { return static_cast<int64_t>(iy) * width + ix; }
  int64_t size() const { return static_cast<int64_t>(width) * height; }
  // Cell containing a world point (may be outside the grid: check contains()).
  Eigen::Vector2i cell_of(double x, double y) const {
    return {static_cast<int>(std::floor((x - origin.x()) / cell_m)),
            static_cast<int>(std::floor((y - origin.y()) / cell_m))};
  }
  Eigen::Vector2d center_of(int ix, int iy) const {
    return {origin.x() + (ix + 0.5) * cell_m, origin.y() + (iy + 0.5) * cell_m};
  }
  double cell_area_m2() const { return cell_m * cell_m; }
};

template <typename T>
struct Grid {
  GridSpec spec;
  std::vector<T> data;

  Grid() = default;
  explicit Grid(const GridSpec& s, T fill = T{}) : spec(s), data(static_cast<size_t>(s.size()), fill) {}
  T& at(int ix, int iy) { return data[static_cast<size_t>(spec.index(ix, iy))]; }
  const T& at(int ix, int iy) const { return data[static_cast<size_t>(spec.index(ix, iy))]; }
  int width() const { return spec.width; }
  int height() const { return spec.height; }
};

}  // namespace ans::nav
