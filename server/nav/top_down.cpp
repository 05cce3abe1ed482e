#include "server/nav/top_down.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "server/nav/polygon.h"

namespace ans::nav {

void NavOptions::validate() const {
  require(cell_m > 0.0, "nav options: cell_m must be > 0");
  require(obstacle_max_m > obstacle_min_m && obstacle_min_m >= 0.0,
          "nav options: need 0 <= obstacle_min_m < obstacle_max_m");
  require(robot_radius_m >= 0.0, "nav options: robot_radius_m must be >= 0");
  require(floor_tolerance_m >= 0.0 && floor_tolerance_m < obstacle_min_m,
          "nav options: floor_tolerance_m must be in [0, obstacle_min_m)");
  require(padding_m >= 0.0, "nav options: padding_m must be >= 0");
  floor.validate();
}

namespace {

using detail::Poly;

// Calls f(ix, iy) for the cells whose centre lies inside the closed polygon (by centre: unbiased area).
template <typename F>
void for_cells_with_centre_in(const Poly& p, const GridSpec& s, F&& f) {
  double ymin = p.v[0].y(), ymax = ymin;
  for (int i = 1; i < p.n; ++i) ymin = std::min(ymin, p.v[i].y()), ymax = std::max(ymax, p.v[i].y());
  const int iy0 = std::max(0, static_cast<int>(std::ceil((ymin - s.origin.y()) / s.cell_m - 0.5)));
  const int iy1 = std::min(s.height - 1, static_cast<int>(std::floor((ymax - s.origin.y()) / s.cell_m - 0.5)));
  for (int iy = iy0; iy <= iy1; ++iy) {
    const double yc = s.origin.y() + (iy + 0.5) * s.cell_m;
    double x0, x1;
    if (!detail::x_extent_in_strip(p, yc, yc, x0, x1)) continue;
    const int ix0 = std::max(0, static_cast<int>(std::ceil((x0 - s.origin.x()) / s.cell_m - 0.5)));
    const int ix1 = std::min(s.width - 1, static_cast<int>(std::floor((x1 - s.origin.x()) / s.cell_m - 0.5)));
    for (int ix = ix0; ix <= ix1; ++ix) f(ix, iy);
  }
}

// Calls f(ix, iy) for every cell the closed polygon touches (conservative rasterisation, half-open cells).
template <typename F>
void for_cells_touched(const Poly& p, const GridSpec& s, F&& f) {
  double ymin = p.v[0].y(), ymax = ymin;
  for (int i = 1; i < p.n; ++i) ymin = std::min(ymin, p.v[i].y()), ymax = std::max(ymax, p.v[i].y());
  const int iy0 = std::max(0, static_cast<int>(std::floor((ymin - s.origin.y()) / s.cell_m)));
  const int iy1 = std::min(s.height - 1, static_cast<int>(std::floor((ymax - s.origin.y()) / s.cell_m)));
  for (int iy = iy0; iy <= iy1; ++iy) {
    const double y0 = s.origin.y() + iy * s.cell_m;
    double x0, x1;
    if (!detail::x_extent_in_strip(p, y0, y0 + s.cell_m, x0, x1)) continue;
    const int ix0 = std::max(0, static_cast<int>(std::floor((x0 - s.origin.x()) / s.cell_m)));
    const int ix1 = std::min(s.width - 1, static_cast<int>(std::floor((x1 - s.origin.x()) / s.cell_m)));
    for (int ix = ix0; ix <= ix1; ++ix) f(ix, iy);
  }
}

// Calls f(ix, iy) for every cell whose centre is closer than r (xy) to the polygon.
template <typename F>
void for_cells_within(const Poly& p, double r, const GridSpec& s, F&& f) {
  double ymin = p.v[0].y(), ymax = ymin;
  for (int i = 1; i < p.n; ++i) ymin = std::min(ymin, p.v[i].y()), ymax = std::max(ymax, p.v[i].y());
  const int iy0 = std::max(0, static_cast<int>(std::floor((ymin - r - s.origin.y()) / s.cell_m - 0.5)));
  const int iy1 = std::min(s.height - 1, static_cast<int>(std::ceil((ymax + r - s.origin.y()) / s.cell_m - 0.5)));
  for (int iy = iy0; iy <= iy1; ++iy) {
    const double yc = s.origin.y() + (iy + 0.5) * s.cell_m;
    double x0, x1;
    if (!detail::x_extent_in_strip(p, yc - r, yc + r, x0, x1)) continue;
    const int ix0 = std::max(0, static_cast<int>(std::floor((x0 - r - s.origin.x()) / s.cell_m - 0.5)));
    const int ix1 = std::min(s.width - 1, static_cast<int>(std::ceil((x1 + r - s.origin.x()) / s.cell_m - 0.5)));
    for (int ix = ix0; ix <= ix1; ++ix) {
      if (detail::dist_point_poly_xy(s.center_of(ix, iy), p) < r) f(ix, iy);
    }
  }
}

GridSpec grid_for(const scene::Mesh& mesh, const NavOptions& o) {
  const Eigen::Vector3f lo = mesh.bounds_min(), hi = mesh.bounds_max();
  GridSpec s;
  s.cell_m = o.cell_m;
  const double pad = o.padding_m + o.robot_radius_m;
  const double x0 = std::floor((lo.x() - pad) / o.cell_m), y0 = std::floor((lo.y() - pad) / o.cell_m);
  s.origin = {x0 * o.cell_m, y0 * o.cell_m};
  s.width = static_cast<int>(std::ceil((hi.x() + pad) / o.cell_m) - x0);
  s.height = static_cast<int>(std::ceil((hi.y() + pad) / o.cell_m) - y0);
  return s;
}

}  // namespace

SceneMaps build_scene_maps(const scene::Mesh& mesh, const NavOptions& options, const FloorQuery& floor) {
  options.validate();
  return build_scene_maps_at(mesh, find_floor_height(mesh, floor, options.floor), options);
}

SceneMaps build_scene_maps_at(const scene::Mesh& mesh, double floor_z, const NavOptions& options) {
  options.validate();
  require(mesh.triangle_count() > 0, "scene " + mesh.source + ": mesh has no triangles");
  SceneMaps m;
  m.scene = mesh.source;
  m.options = options;
  m.floor_z = floor_z;
  m.spec = grid_for(mesh, options);
  require(m.spec.size() <= (int64_t{1} << 28),
          "scene " + mesh.source + ": top-down grid too large (" + std::to_string(m.spec.width) + " x " +
              std::to_string(m.spec.height) + " cells); check the unit scale");
  m.obstacle = Grid<uint8_t>(m.spec, 0);
  m.floor = Grid<uint8_t>(m.spec, 0);
  Grid<uint8_t> near_obstacle(m.spec, 0);

  const double band_lo = floor_z + options.obstacle_min_m, band_hi = floor_z + options.obstacle_max_m;
  const double r = options.robot_radius_m;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[3 * t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[3 * t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[3 * t + 2]];
    const Poly band = detail::clip_triangle_z(a, b, c, band_lo, band_hi);
    if (band.n > 0) {
      for_cells_touched(band, m.spec, [&](int ix, int iy) { m.obstacle.at(ix, iy) = 1; });
      if (r > 0.0) for_cells_within(band, r, m.spec, [&](int ix, int iy) { near_obstacle.at(ix, iy) = 1; });
    }
    if (is_walkable_face(a, b, c, options.floor)) {
      const Poly walk = detail::clip_triangle_z(a, b, c, floor_z - options.floor_tolerance_m,
                                                floor_z + options.floor_tolerance_m);
      if (walk.n >= 3) for_cells_with_centre_in(walk, m.spec, [&](int ix, int iy) { m.floor.at(ix, iy) = 1; });
    }
  }

  // Offsets of the cells whose square comes closer than r to a cell centre: a non-floor one there blocks the cell.
  std::vector<Eigen::Vector2i> disk;
  const int k = static_cast<int>(std::ceil(r / options.cell_m + 0.5));
  for (int dy = -k; dy <= k; ++dy) {
    for (int dx = -k; dx <= k; ++dx) {
      const double ex = std::max(0.0, (std::abs(dx) - 0.5) * options.cell_m);
      const double ey = std::max(0.0, (std::abs(dy) - 0.5) * options.cell_m);
      if ((dx != 0 || dy != 0) && ex * ex + ey * ey < r * r) disk.push_back({dx, dy});
    }
  }
  m.navigable = Grid<uint8_t>(m.spec, 0);
  for (int iy = 0; iy < m.spec.height; ++iy) {
    for (int ix = 0; ix < m.spec.width; ++ix) {
      if (!m.floor.at(ix, iy) || m.obstacle.at(ix, iy) || near_obstacle.at(ix, iy)) continue;
      bool ok = true;
      for (const auto& d : disk) {
        const int x = ix + d.x(), y = iy + d.y();
        if (!m.spec.contains(x, y) || !m.floor.at(x, y)) {
          ok = false;
          break;
        }
      }
      m.navigable.at(ix, iy) = ok ? 1 : 0;
    }
  }
  label_components(m);
  return m;
}

void label_components(SceneMaps& m) {
  m.component = Grid<int32_t>(m.spec, -1);
  m.component_cells.clear();
  std::vector<int64_t> stack;
  const int w = m.spec.width, h = m.spec.height;
  for (int64_t start = 0; start < m.spec.size(); ++start) {
    if (!m.navigable.data[start] || m.component.data[start] >= 0) continue;
    const auto label = static_cast<int32_t>(m.component_cells.size());
    int64_t count = 0;
    stack.push_back(start);
    m.component.data[start] = label;
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      ++count;
      const int ix = static_cast<int>(i % w), iy = static_cast<int>(i / w);
      const int64_t nb[4] = {ix > 0 ? i - 1 : -1, ix + 1 < w ? i + 1 : -1, iy > 0 ? i - w : -1, iy + 1 < h ? i + w : -1};
      for (int64_t j : nb) {
        if (j >= 0 && m.navigable.data[j] && m.component.data[j] < 0) {
          m.component.data[j] = label;
          stack.push_back(j);
        }
      }
    }
    m.component_cells.push_back(count);
  }
}

Eigen::Vector2i SceneMaps::navigable_cell_near(const Eigen::Vector2d& xy, double snap_m) const {
  const Eigen::Vector2i c = spec.cell_of(xy.x(), xy.y());
  if (spec.contains(c.x(), c.y()) && navigable.at(c.x(), c.y())) return c;
  const int k = static_cast<int>(std::ceil(snap_m / spec.cell_m));
  double best = 1e300;
  Eigen::Vector2i best_cell{-1, -1};
  for (int dy = -k; dy <= k; ++dy) {
    for (int dx = -k; dx <= k; ++dx) {
      const int x = c.x() + dx, y = c.y() + dy;
      if (!spec.contains(x, y) || !navigable.at(x, y)) continue;
      const double d = (spec.center_of(x, y) - xy).norm();
      if (d <= snap_m && d < best) best = d, best_cell = {x, y};
    }
  }
  if (best_cell.x() < 0) {
    std::ostringstream os;
    os << "scene " << scene << ": position (" << xy.x() << ", " << xy.y() << ") is not on the navigable area";
    throw Error(os.str());
  }
  return best_cell;
}

ExplorableRegion SceneMaps::explorable(const Eigen::Vector2d& start_xy) const {
  const Eigen::Vector2i c = navigable_cell_near(start_xy);
  ExplorableRegion r;
  r.component = component.at(c.x(), c.y());
  r.cells = component_cells[static_cast<size_t>(r.component)];
  r.area_m2 = static_cast<double>(r.cells) * spec.cell_area_m2();
  return r;
}

double SceneMaps::navigable_area_m2() const {
  int64_t n = 0;
  for (uint8_t v : navigable.data) n += v;
  return static_cast<double>(n) * spec.cell_area_m2();
}

}  // namespace ans::nav
