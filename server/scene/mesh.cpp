#include "server/scene/mesh.h"

#include <limits>
#include <unordered_map>

namespace ans::scene {

Eigen::Vector3f Mesh::bounds_min() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  for (const auto& p : positions) m = m.cwiseMin(p);
  return m;
}

Eigen::Vector3f Mesh::bounds_max() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
  for (const auto& p : positions) m = m.cwiseMax(p);
  return m;
}

void Mesh::append(const Mesh& other) {
  const auto vbase = static_cast<uint32_t>(positions.size());
  const bool had_colors = !colors.empty() || positions.empty();
  const bool had_uvs = !uvs.empty() || positions.empty();
  // Keep per-vertex arrays either complete or empty.
  if (!other.colors.empty() && !had_colors) colors.assign(positions.size(), Eigen::Vector3f::Ones());
  if (!other.uvs.empty() && !had_uvs) uvs.assign(positions.size(), Eigen::Vector2f::Zero());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  if (!other.colors.empty()) colors.insert(colors.end(), other.colors.begin(), other.colors.end());
  else if (!colors.empty()) colors.resize(positions.size(), Eigen::Vector3f::Ones());
  if (!other.uvs.empty()) uvs.insert(uvs.end(), other.uvs.begin(), other.uvs.end());
  else if (!uvs.empty()) uvs.resize(positions.size(), Eigen::Vector2f::Zero());

  const int tbase = static_cast<int>(textures.size());
  textures.insert(textures.end(), other.textures.begin(), other.textures.end());

  std::unordered_map<std::string, uint32_t> by_name;
  for (uint32_t i = 0; i < materials.size(); ++i) by_name.emplace(materials[i].name, i);
  std::vector<uint32_t> remap(other.materials.size());
  for (size_t i = 0; i < other.materials.size(); ++i) {
    Material m = other.materials[i];
    if (m.texture >= 0) m.texture += tbase;
    auto it = by_name.find(m.name);
    if (it != by_name.end() && m.texture < 0 && materials[it->second].texture < 0 &&
        materials[it->second].base_color.isApprox(m.base_color)) {
      remap[i] = it->second;
    } else {
      remap[i] = static_cast<uint32_t>(materials.size());
      by_name.emplace(m.name, remap[i]);
      materials.push_back(std::move(m));
    }
  }
  for (uint32_t idx : other.indices) indices.push_back(idx + vbase);
  for (uint32_t m : other.triangle_material) triangle_material.push_back(remap.at(m));
}

}  // namespace ans::scene
