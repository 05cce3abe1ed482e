#pragma once
// The immutable, shared part of an environment: one per scene, built once, used read-only (std::shared_ptr<const>)
// by every environment stepping in it (the Drake/MuJoCo "model" half; EnvState is the "data" half).
// Holds the mesh, the render scene (BVH), the floor height, the ground-truth top-down maps (cached on disk next to
// the scene file), the collision field, and the floor material under each cell (the motion model's floor_material
// covariate), so an episode reset is lookups only.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "server/nav/grid.h"
#include "server/nav/top_down.h"
#include "server/render/render_scene.h"
#include "server/scene/loader.h"
#include "server/scene/mesh.h"
#include "server/sim/collision.h"

namespace ans::sim {

struct SceneModelOptions {
  nav::NavOptions nav;                 // cell size, obstacle band 0.25..1.5 m, robot radius 0.1 m
  render::RenderSceneOptions render;
  scene::LoadOptions load;             // for scene files (up axis, unit scale)
  bool use_map_cache = true;           // read/write "<scene>.navmaps-<key>.bin.gz" next to scene files
  void validate() const;
};

class SceneModel {
 public:
  // From a mesh already in memory (procedural scenes, tests). floor: where the episode starts (multi-floor meshes).
  static std::shared_ptr<const SceneModel> build(scene::Mesh mesh, const SceneModelOptions& options = {},
                                                 const nav::FloorQuery& floor = {});
  // From a scene file: load_mesh + maps from the cache when valid (else built and cached).
  static std::shared_ptr<const SceneModel> load(const std::filesystem::path& file,
                                                const SceneModelOptions& options = {},
                                                const nav::FloorQuery& floor = {});

  // Another floor of a loaded multi-floor scene (file: where its maps are cached): the maps, ground truth and
  // collision of the floor under `floor`; the mesh is copied, the renderer's scene shared.
  static std::shared_ptr<const SceneModel> other_floor(const SceneModel& base, const std::filesystem::path& file,
                                                       const nav::FloorQuery& floor);

  const std::string& id() const { return maps_.scene; }
  const scene::Mesh& mesh() const { return mesh_; }
  const render::RenderScene& render_scene() const { return *render_; }
  double floor_z() const { return maps_.floor_z; }
  const nav::SceneMaps& maps() const { return maps_; }
  const nav::GridSpec& spec() const { return maps_.spec; }
  const CollisionMap& collision() const { return collision_; }
  const SceneModelOptions& options() const { return options_; }

  // Material index of the floor under each cell (-1: none), and its name ("" for none).
  const nav::Grid<int16_t>& floor_material() const { return floor_material_; }
  const std::string& floor_material_name(double x, double y) const;
  int floor_material_at(double x, double y) const;

  // The explorable region (navigable component) of a start position; throws ans::Error off the navigable area.
  nav::ExplorableRegion explorable(const Eigen::Vector2d& start_xy) const { return maps_.explorable(start_xy); }

 private:
  SceneModel() = default;
  void finish();  // floor materials + collision map (+ the renderer's scene unless set), after mesh_/maps_ are set
  void make_maps(const std::filesystem::path& file, const nav::FloorQuery& floor);  // cached next to `file`

  SceneModelOptions options_;
  scene::Mesh mesh_;
  std::shared_ptr<const render::RenderScene> render_;
  nav::SceneMaps maps_;
  CollisionMap collision_;
  nav::Grid<int16_t> floor_material_;
};

}  // namespace ans::sim
