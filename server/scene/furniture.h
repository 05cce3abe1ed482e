#pragma once
// Furniture for generated rooms, chosen by room type and placed on the layout's cell grid: against walls (beds,
// sofas, shelves, counters), free-standing with clearance (tables with chairs, columns), and flat (rugs, carpets).
// Door zones stay clear so every room remains reachable.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "common/rng.h"
#include "server/scene/layout.h"
#include "server/scene/mesh_builder.h"

namespace ans::scene {

// Occupancy of layout cells while furnishing.
enum Occupancy : uint8_t { kFree = 0, kWall = 1, kObstacle = 2, kReserved = 3 };

// Geometry between these heights above the floor blocks a robot (as in Active Neural SLAM's ground-truth maps).
constexpr double kObstacleMinZ = 0.25, kObstacleMaxZ = 1.5;

struct FurnitureItem {
  std::string kind;           // table, chair, bed, sofa, shelf, rug, column, ...
  int room = -1;
  Eigen::Vector3d lo, hi;     // world bounds, metres
  bool obstacle = false;      // has geometry between kObstacleMinZ and kObstacleMaxZ
};

struct FurnishParams {
  double ceiling_m = 2.8;
  double density = 1.0;  // 0 = empty rooms, 1 = typical, 2 = cluttered
  // Returns the material index for a name such as "furniture_table" (the generator owns colours and textures).
  std::function<int(const std::string&)> material;
};

// Adds furniture geometry to `builder` and marks obstacle cells in `occupancy` (nx * ny, Occupancy values).
std::vector<FurnitureItem> furnish(const Layout& layout, const FurnishParams& params, std::vector<uint8_t>& occupancy,
                                   MeshBuilder& builder, Rng& rng);

}  // namespace ans::scene
