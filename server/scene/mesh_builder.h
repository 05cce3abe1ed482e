#pragma once
// Builds a Mesh from axis-aligned quads and boxes, then tessellates every quad into a grid whose cell edge is chosen
// so the whole scene hits a triangle budget (real scans have 50k-1M triangles; renderer benchmarks need that).
#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "server/scene/mesh.h"

namespace ans::scene {

class MeshBuilder {
 public:
  // Returns the index of a material; equal (name, colour, texture) share one entry.
  int material(const std::string& name, const Eigen::Vector3f& base_color, int texture = -1);
  int add_texture(Texture texture);

  // A quad o + s*u + t*v, s,t in [0,1], facing u x v. uv_scale_m: metres per texture repeat (UVs are metric).
  // edge_scale: this quad's tessellation edge relative to the scene's (> 1 = coarser, e.g. flat room shells).
  void add_quad(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v, int material,
                double uv_scale_m = 1.0, double edge_scale = 1.0);
  // Axis-aligned box; face order -x, +x, -y, +y, -z, +z; a material of -1 skips that face.
  void add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const std::array<int, 6>& face_material,
               double uv_scale_m = 1.0, double edge_scale = 1.0);
  void add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int material, bool bottom = false,
               double uv_scale_m = 1.0);

  size_t quad_count() const { return quads_.size(); }
  size_t triangles_for_edge(double edge_m) const;
  // The largest tessellation edge (metres) whose triangle count does not exceed target (at least one per quad).
  // A quad is tessellated with edge_m x its edge_scale.
  double edge_for_target(size_t target_triangles) const;
  // Tessellates with the given edge; vertex colours get a small deterministic position noise (scan-like shading).
  Mesh build(double edge_m, const std::string& source) const;

 private:
  struct Quad {
    Eigen::Vector3d o, u, v;
    int material;
    double uv_scale_m;
    double edge_scale;
  };
  std::vector<Quad> quads_;
  std::vector<Material> materials_;
  std::vector<Texture> textures_;
  std::map<std::tuple<std::string, int, int, int, int>, int> material_index_;
};

}  // namespace ans::scene
