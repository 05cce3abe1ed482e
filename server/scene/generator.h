#pragma once
// Procedural Gibson/MP3D-style single-floor scenes (homes and offices), since licensed scans cannot be shipped.
// Layout (layout.h): 1-12 rooms, rectangles and L-shapes, corridors, walls with thickness, door openings >= 0.8 m.
// Furniture (furniture.h): rugs ~1 cm, tables with open space beneath, beds, sofas, shelves, columns, chairs.
// Surfaces are tessellated to a triangle budget (default 50k, x `detail`), coloured or textured (embedded 64x64
// procedural textures), with material names that say what they are (floor_wood, wall_paint, furniture_table, ...).
// The mesh is in the ans world frame (z up, metres); the floor is z = 0 and the footprint starts at (0, 0).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "server/scene/furniture.h"
#include "server/scene/layout.h"
#include "server/scene/mesh.h"

namespace ans::scene {

// Size classes by free floor area (floor inside the walls minus furniture footprints that block a robot), after
// the paper's Gibson splits (small 16-36 m2, large 55-100 m2) plus MP3D-like homes.
enum class SizeClass { Small, Large, XL };
SizeClass parse_size_class(std::string_view name);  // small | large | xl
const char* to_string(SizeClass size);
struct AreaRange { double lo_m2, hi_m2; };
AreaRange area_range(SizeClass size);  // small 16-36, large 55-100, xl 100-300

enum class Split { Train, Val, Test };
Split parse_split(std::string_view name);  // train | val | test
const char* to_string(Split split);
// Seeds of different splits never coincide (the split is in the top two bits), so the splits are disjoint.
uint64_t split_scene_seed(Split split, uint64_t seed, uint32_t index);

struct GeneratorConfig {
  SizeClass size = SizeClass::Small;
  double detail = 1.0;                // multiplies the triangle budget (10 -> ~500k triangles)
  size_t target_triangles = 50000;    // at detail 1
  double office_probability = 0.3;    // else a home
  double furniture_density = 1.0;     // 0 = empty rooms
  bool textures = true;               // false: base colours only
  // Floors, walls and ceilings are tessellated this many times coarser than furniture: like a decimated scan, flat
  // room surfaces get large triangles and objects the detail (and rays that hit walls traverse a shallower BVH).
  double shell_edge_scale = 8.0;
  void validate() const;
};

struct GeneratedScene {
  std::string id;
  SizeClass size = SizeClass::Small;
  bool office = false;
  uint64_t seed = 0;
  Mesh mesh;
  Layout layout;                          // rooms (polygons, types), doors, walls
  std::vector<FurnitureItem> furniture;
  double floor_area_m2 = 0.0;             // floor inside the walls
  double free_area_m2 = 0.0;              // floor_area minus footprints of robot-blocking furniture
  double ceiling_m = 2.8;
  double door_height_m = 2.05;
  double tessellation_edge_m = 0.0;       // the quad grid edge used to meet the triangle budget
};

GeneratedScene generate_scene(const GeneratorConfig& config, uint64_t seed, const std::string& id = "");

}  // namespace ans::scene
