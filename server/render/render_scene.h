#pragma once
// A scene ready for ray casting: built once from a const Mesh (BVH build -> commit), then only queried. Share it
// read-only between every environment that uses the scene: std::shared_ptr<const RenderScene>.
// The public header has no Embree include; the Embree handles and shading arrays live in render_scene_data.h.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "server/scene/mesh.h"

namespace ans::render {

struct RenderSceneOptions {
  // RTC_SCENE_FLAG_ROBUST: watertight edges (no rays slipping between triangles) at some speed cost.
  bool robust = false;
  // RTC_SCENE_FLAG_COMPACT: a smaller BVH (less memory per scene) at some speed cost.
  bool compact = false;
};

class RenderScene {
 public:
  // Copies what rendering needs out of the mesh (the mesh may be dropped afterwards) and builds a high-quality BVH.
  // Bad mesh data (indices out of range, NaN positions, mismatched per-vertex arrays, bad material or texture
  // references) -> ans::Error naming mesh.source and the problem.
  static std::shared_ptr<const RenderScene> build(const scene::Mesh& mesh, const RenderSceneOptions& options = {});

  ~RenderScene();
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  const std::string& source() const;
  size_t triangle_count() const;
  size_t material_count() const;
  Eigen::Vector3f bounds_min() const;
  Eigen::Vector3f bounds_max() const;
  double build_ms() const;  // wall time of the BVH build, for benchmarks and logs

  struct Data;  // internal (render_scene_data.h)
  const Data& data() const { return *data_; }

 private:
  RenderScene();
  std::unique_ptr<Data> data_;
};

}  // namespace ans::render
