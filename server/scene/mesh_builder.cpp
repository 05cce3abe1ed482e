#include "server/scene/mesh_builder.h"

#include <Eigen/Geometry>
#include <cmath>

#include "server/scene/random.h"

namespace ans::scene {

int MeshBuilder::material(const std::string& name, const Eigen::Vector3f& base_color, int texture) {
  const Eigen::Vector3i c = (base_color * 255.0f).array().round().cast<int>();
  const auto key = std::make_tuple(name, c.x(), c.y(), c.z(), texture);
  auto it = material_index_.find(key);
  if (it != material_index_.end()) return it->second;
  materials_.push_back(Material{name, base_color, texture});
  const int idx = static_cast<int>(materials_.size()) - 1;
  material_index_.emplace(key, idx);
  return idx;
}

int MeshBuilder::add_texture(Texture texture) {
  textures_.push_back(std::move(texture));
  return static_cast<int>(textures_.size()) - 1;
}

void MeshBuilder::add_quad(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v, int material,
                           double uv_scale_m, double edge_scale) {
  if (material < 0 || u.squaredNorm() < 1e-12 || v.squaredNorm() < 1e-12) return;
  quads_.push_back({o, u, v, material, uv_scale_m, edge_scale});
}

void MeshBuilder::add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const std::array<int, 6>& m,
                          double uv_scale_m, double edge_scale) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d dx(d.x(), 0, 0), dy(0, d.y(), 0), dz(0, 0, d.z());
  const double s = uv_scale_m, e = edge_scale;
  add_quad(lo, dz, dy, m[0], s, e);                        // -x
  add_quad({hi.x(), lo.y(), lo.z()}, dy, dz, m[1], s, e);  // +x
  add_quad(lo, dx, dz, m[2], s, e);                        // -y
  add_quad({lo.x(), hi.y(), lo.z()}, dz, dx, m[3], s, e);  // +y
  add_quad(lo, dy, dx, m[4], s, e);                        // -z
  add_quad({lo.x(), lo.y(), hi.z()}, dx, dy, m[5], s, e);  // +z
}

void MeshBuilder::add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int material, bool bottom,
                          double uv_scale_m) {
  add_box(lo, hi, {material, material, material, material, bottom ? material : -1, material}, uv_scale_m);
}

namespace {
int cells(double len, double edge) { return std::max(1, static_cast<int>(std::ceil(len / edge - 1e-9))); }

float position_noise(const Eigen::Vector3f& p) {
  const auto q = (p * 20.0f).array().round().cast<int64_t>();
  const uint64_t h = mix64(static_cast<uint64_t>(q.x()) * 73856093ull ^ static_cast<uint64_t>(q.y()) * 19349663ull ^
                           static_cast<uint64_t>(q.z()) * 83492791ull);
  return static_cast<float>(h >> 40) / static_cast<float>(1 << 24);
}
}  // namespace

size_t MeshBuilder::triangles_for_edge(double edge_m) const {
  size_t n = 0;
  for (const Quad& q : quads_) {
    const double e = edge_m * q.edge_scale;
    n += 2u * cells(q.u.norm(), e) * cells(q.v.norm(), e);
  }
  return n;
}

double MeshBuilder::edge_for_target(size_t target_triangles) const {
  double lo = 0.01, hi = 100.0;  // triangles_for_edge is non-increasing in the edge
  if (triangles_for_edge(lo) <= target_triangles) return lo;
  for (int i = 0; i < 40; ++i) {
    const double mid = std::sqrt(lo * hi);
    (triangles_for_edge(mid) <= target_triangles ? hi : lo) = mid;
  }
  return hi;
}

Mesh MeshBuilder::build(double edge_m, const std::string& source) const {
  Mesh mesh;
  mesh.source = source;
  mesh.materials = materials_;
  mesh.textures = textures_;
  const size_t nt = triangles_for_edge(edge_m);
  mesh.indices.reserve(3 * nt);
  mesh.triangle_material.reserve(nt);
  for (const Quad& q : quads_) {
    const double lu = q.u.norm(), lv = q.v.norm();
    const int nu = cells(lu, edge_m * q.edge_scale), nv = cells(lv, edge_m * q.edge_scale);
    const auto base = static_cast<uint32_t>(mesh.positions.size());
    for (int j = 0; j <= nv; ++j) {
      for (int i = 0; i <= nu; ++i) {
        const double s = static_cast<double>(i) / nu, t = static_cast<double>(j) / nv;
        const Eigen::Vector3f p = (q.o + s * q.u + t * q.v).cast<float>();
        mesh.positions.push_back(p);
        mesh.uvs.emplace_back(static_cast<float>(s * lu / q.uv_scale_m), static_cast<float>(t * lv / q.uv_scale_m));
        mesh.colors.push_back(Eigen::Vector3f::Constant(1.0f - 0.1f * position_noise(p)));
      }
    }
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const uint32_t a = base + j * (nu + 1) + i, b = a + 1, c = a + nu + 2, d = a + nu + 1;
        mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
        mesh.triangle_material.insert(mesh.triangle_material.end(), 2, static_cast<uint32_t>(q.material));
      }
    }
  }
  return mesh;
}

}  // namespace ans::scene
