#pragma once
// Ground-truth top-down maps of one floor of a scene, computed once and shared read-only by every environment.
//
// Definitions (cell = GridSpec of grid.h, 5 cm by default; h = height above the floor height floor_z):
// - obstacle:  in-band geometry (any triangle part with h in [obstacle_min_m, obstacle_max_m], 0.25..1.5 m as the
//              reference) touches the cell. Exact conservative rasterisation of the clipped triangles (a vertical
//              wall marks every cell its segment crosses), not point sampling.
// - floor:     the cell centre lies under a walkable (upward, <= max_slope) surface with |h| <= floor_tolerance_m.
// - navigable: floor, not obstacle, the cell centre at least robot_radius_m (xy) from all in-band geometry (exact
//              distance to the clipped triangles) and from every non-floor cell (no hanging over holes or edges).
// - component: 4-connected components of the navigable cells; the explorable region of an episode is the
//              component of its start cell (so a reset is a lookup, not a recomputation).
#include <cstdint>
#include <string>
#include <vector>

#include "server/nav/floor.h"
#include "server/nav/grid.h"
#include "server/scene/mesh.h"

namespace ans::nav {

struct NavOptions {
  double cell_m = 0.05;
  double obstacle_min_m = 0.25;   // above the floor
  double obstacle_max_m = 1.5;    // robot height: geometry above does not block it
  double robot_radius_m = 0.1;
  double floor_tolerance_m = 0.1; // walkable surfaces within this of the floor height are floor
  double padding_m = 0.25;        // grid margin around the mesh bounds
  FloorOptions floor;
  void validate() const;
};

struct ExplorableRegion {
  int component = -1;
  int64_t cells = 0;
  double area_m2 = 0.0;
};

struct SceneMaps {
  std::string scene;  // mesh source, for messages
  NavOptions options;
  double floor_z = 0.0;
  GridSpec spec;      // origin snapped to a multiple of cell_m
  Grid<uint8_t> obstacle, floor, navigable;  // 0/1
  Grid<int32_t> component;                   // -1 where not navigable
  std::vector<int64_t> component_cells;      // cells per component

  // The navigable cell at xy, or the nearest navigable one within `snap_m` (start positions from other tools may sit
  // on an eroded border); throws ans::Error naming the scene when there is none.
  Eigen::Vector2i navigable_cell_near(const Eigen::Vector2d& xy, double snap_m = 0.1) const;
  ExplorableRegion explorable(const Eigen::Vector2d& start_xy) const;
  double navigable_area_m2() const;
};

SceneMaps build_scene_maps(const scene::Mesh& mesh, const NavOptions& options = {}, const FloorQuery& floor = {});
// Same, with a known floor height (skips floor detection).
SceneMaps build_scene_maps_at(const scene::Mesh& mesh, double floor_z, const NavOptions& options = {});

// Recomputes component/component_cells from navigable (used after loading a cache file).
void label_components(SceneMaps& maps);

}  // namespace ans::nav
