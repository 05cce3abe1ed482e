#include "server/sim/scene_model.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/geometry.h"
#include "common/log.h"
#include "server/nav/map_cache.h"

namespace ans::sim {

void SceneModelOptions::validate() const {
  nav.validate();
  load.validate();
}

namespace {

// For each cell, the material of the highest upward-facing triangle near the floor covering the cell centre.
nav::Grid<int16_t> rasterise_floor_materials(const scene::Mesh& mesh, const nav::SceneMaps& maps) {
  const nav::GridSpec& s = maps.spec;
  nav::Grid<int16_t> material(s, -1);
  nav::Grid<float> top(s, -1e30f);
  const double cos_slope = std::cos(maps.options.floor.max_slope_deg * kPi / 180.0);
  const double tol = maps.options.floor_tolerance_m;
  const bool have_materials = !mesh.triangle_material.empty();
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3d a = mesh.positions[mesh.indices[3 * t]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len <= 0.0 || n.z() / len < cos_slope) continue;
    const double zmin = std::min({a.z(), b.z(), c.z()}), zmax = std::max({a.z(), b.z(), c.z()});
    if (zmax < maps.floor_z - tol || zmin > maps.floor_z + tol) continue;
    const int mat = have_materials ? static_cast<int>(mesh.triangle_material[t]) : -1;
    const Eigen::Vector2i lo = s.cell_of(std::min({a.x(), b.x(), c.x()}), std::min({a.y(), b.y(), c.y()}));
    const Eigen::Vector2i hi = s.cell_of(std::max({a.x(), b.x(), c.x()}), std::max({a.y(), b.y(), c.y()}));
    const double area2 = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (area2 == 0.0) continue;
    for (int iy = std::max(0, lo.y()); iy <= std::min(s.height - 1, hi.y()); ++iy)
      for (int ix = std::max(0, lo.x()); ix <= std::min(s.width - 1, hi.x()); ++ix) {
        const Eigen::Vector2d p = s.center_of(ix, iy);
        // Barycentric coordinates of the cell centre in the projected triangle.
        const double w1 = ((b.x() - p.x()) * (c.y() - p.y()) - (c.x() - p.x()) * (b.y() - p.y())) / area2;
        const double w2 = ((c.x() - p.x()) * (a.y() - p.y()) - (a.x() - p.x()) * (c.y() - p.y())) / area2;
        const double w3 = 1.0 - w1 - w2;
        if (w1 < 0.0 || w2 < 0.0 || w3 < 0.0) continue;
        const float z = static_cast<float>(w1 * a.z() + w2 * b.z() + w3 * c.z());
        if (z > top.at(ix, iy)) {
          top.at(ix, iy) = z;
          material.at(ix, iy) = static_cast<int16_t>(mat);
        }
      }
  }
  return material;
}

}  // namespace

void SceneModel::finish() {
  collision_ = CollisionMap(maps_.navigable);
  floor_material_ = rasterise_floor_materials(mesh_, maps_);
  if (!render_) render_ = render::RenderScene::build(mesh_, options_.render);
}

std::shared_ptr<const SceneModel> SceneModel::build(scene::Mesh mesh, const SceneModelOptions& options,
                                                    const nav::FloorQuery& floor) {
  options.validate();
  std::shared_ptr<SceneModel> m(new SceneModel());
  m->options_ = options;
  m->maps_ = nav::build_scene_maps(mesh, options.nav, floor);
  m->mesh_ = std::move(mesh);
  m->finish();
  return m;
}

void SceneModel::make_maps(const std::filesystem::path& file, const nav::FloorQuery& floor) {
  if (options_.use_map_cache) {
    // One cache file per floor: the key covers the geometry, the options and the floor height (cheap to find).
    const double floor_z = nav::find_floor_height(mesh_, floor, options_.nav.floor);
    const uint64_t key = nav::scene_maps_key(nav::mesh_hash(mesh_), options_.nav, floor_z);
    maps_ = nav::load_or_build_scene_maps(mesh_, options_.nav, floor, nav::scene_maps_cache_path(file, key));
  } else {
    maps_ = nav::build_scene_maps(mesh_, options_.nav, floor);
  }
  log::debug("sim", "scene ", file.string(), ": floor z ", maps_.floor_z, ", navigable ", maps_.navigable_area_m2(),
             " m2");
}

std::shared_ptr<const SceneModel> SceneModel::load(const std::filesystem::path& file, const SceneModelOptions& options,
                                                   const nav::FloorQuery& floor) {
  options.validate();
  std::shared_ptr<SceneModel> m(new SceneModel());
  m->options_ = options;
  m->mesh_ = scene::load_mesh(file, options.load);
  m->make_maps(file, floor);
  m->finish();
  return m;
}

std::shared_ptr<const SceneModel> SceneModel::other_floor(const SceneModel& base, const std::filesystem::path& file,
                                                          const nav::FloorQuery& floor) {
  std::shared_ptr<SceneModel> m(new SceneModel());
  m->options_ = base.options_;
  m->mesh_ = base.mesh_;
  m->render_ = base.render_;
  m->make_maps(file, floor);
  m->finish();
  return m;
}

int SceneModel::floor_material_at(double x, double y) const {
  const Eigen::Vector2i c = floor_material_.spec.cell_of(x, y);
  return floor_material_.spec.contains(c.x(), c.y()) ? floor_material_.at(c.x(), c.y()) : -1;
}

const std::string& SceneModel::floor_material_name(double x, double y) const {
  static const std::string kNone;
  const int m = floor_material_at(x, y);
  return m >= 0 && m < static_cast<int>(mesh_.materials.size()) ? mesh_.materials[static_cast<size_t>(m)].name : kNone;
}

}  // namespace ans::sim
