#include "server/render/render_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "common/error.h"
#include "server/render/render_scene_data.h"

namespace ans::render {
namespace {

uint32_t pack_rgba8(const Eigen::Vector3f& c) {
  auto q = [](float x) { return static_cast<uint32_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f)); };
  return q(c.x()) | (q(c.y()) << 8) | (q(c.z()) << 16) | (255u << 24);
}

// Everything that would make Embree or the shader read out of bounds, checked before anything is copied.
void validate_mesh(const scene::Mesh& m) {
  const std::string name = m.source.empty() ? std::string("<mesh>") : m.source;
  auto bad = [&](const std::string& what) { throw Error("render scene " + name + ": " + what); };
  const size_t nv = m.positions.size();
  if (m.indices.empty()) bad("no triangles");
  if (m.indices.size() % 3 != 0) bad("index count " + std::to_string(m.indices.size()) + " is not a multiple of 3");
  if (nv > UINT32_MAX) bad("too many vertices");
  for (size_t i = 0; i < m.indices.size(); ++i)
    if (m.indices[i] >= nv)
      bad("index " + std::to_string(m.indices[i]) + " at " + std::to_string(i) + " out of range (" +
          std::to_string(nv) + " vertices)");
  for (size_t i = 0; i < nv; ++i)
    if (!m.positions[i].allFinite()) bad("vertex " + std::to_string(i) + " has a non-finite position");
  if (!m.colors.empty() && m.colors.size() != nv)
    bad(std::to_string(m.colors.size()) + " vertex colours for " + std::to_string(nv) + " vertices");
  if (!m.uvs.empty() && m.uvs.size() != nv)
    bad(std::to_string(m.uvs.size()) + " UVs for " + std::to_string(nv) + " vertices");
  if (m.triangle_material.size() != m.triangle_count())
    bad(std::to_string(m.triangle_material.size()) + " triangle materials for " + std::to_string(m.triangle_count()) +
        " triangles");
  if (m.materials.empty()) bad("no materials");
  if (m.materials.size() > 65535) bad("more than 65535 materials");
  if (m.textures.size() > 32767) bad("more than 32767 textures");
  for (size_t t = 0; t < m.triangle_material.size(); ++t)
    if (m.triangle_material[t] >= m.materials.size())
      bad("triangle " + std::to_string(t) + " uses material " + std::to_string(m.triangle_material[t]) + " of " +
          std::to_string(m.materials.size()));
  for (const auto& mat : m.materials) {
    if (mat.texture >= static_cast<int>(m.textures.size()))
      bad("material " + mat.name + " uses texture " + std::to_string(mat.texture) + " of " +
          std::to_string(m.textures.size()));
    if (!mat.base_color.allFinite()) bad("material " + mat.name + " has a non-finite base colour");
  }
  size_t texels = 1;
  for (const auto& tex : m.textures) {
    texels += tex.rgb.size() / 3;
    if (tex.width < 1 || tex.height < 1 || tex.rgb.size() != static_cast<size_t>(tex.width) * tex.height * 3)
      bad("texture " + tex.name + " has " + std::to_string(tex.rgb.size()) + " bytes for " +
          std::to_string(tex.width) + "x" + std::to_string(tex.height) + " RGB8");
  }
  if (texels > static_cast<size_t>(INT32_MAX)) bad("textures hold more than 2^31 texels");
  for (size_t i = 0; i < m.uvs.size(); ++i)
    if (!m.uvs[i].allFinite()) bad("vertex " + std::to_string(i) + " has a non-finite UV");
}

}  // namespace

RenderScene::RenderScene() : data_(std::make_unique<Data>()) {}

RenderScene::~RenderScene() {
  if (data_ && data_->scene) rtcReleaseScene(data_->scene);
}

std::shared_ptr<const RenderScene> RenderScene::build(const scene::Mesh& mesh, const RenderSceneOptions& options) {
  validate_mesh(mesh);
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<RenderScene> result(new RenderScene());
  Data& d = *result->data_;
  d.device = RenderDevice::instance();
  d.source = mesh.source.empty() ? std::string("<mesh>") : mesh.source;
  d.bounds_min = mesh.bounds_min();
  d.bounds_max = mesh.bounds_max();
  d.material_count = mesh.materials.size();

  const size_t nv = mesh.positions.size(), nt = mesh.triangle_count();
  d.vertices.resize(nv * 4 + 4, 0.0f);  // +1 spare vertex: Embree may load 16 bytes past the last one
  for (size_t i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) d.vertices[4 * i + k] = mesh.positions[i][k];
  d.indices = mesh.indices;

  // Shading arrays. Texture lookups happen only for textured materials on meshes with UVs.
  d.tri.resize(nt);
  bool any_texture = false;
  for (size_t t = 0; t < nt; ++t) {
    const auto& mat = mesh.materials[mesh.triangle_material[t]];
    d.tri[t].material = static_cast<uint16_t>(mesh.triangle_material[t]);
    any_texture |= mat.texture >= 0 && !mesh.uvs.empty();
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = mesh.indices[3 * t + k];
      const Eigen::Vector3f vc = mesh.colors.empty() ? Eigen::Vector3f::Ones() : mesh.colors[v];
      d.tri[t].rgba[k] = pack_rgba8(mat.base_color.cwiseProduct(vc));
    }
  }
  if (any_texture) {
    d.textured = true;
    d.tri_tex.resize(nt);
    for (size_t t = 0; t < nt; ++t) {
      TriShadeTex& r = d.tri_tex[t];
      std::copy_n(d.tri[t].rgba, 3, r.rgba);
      r.material = d.tri[t].material;
      r.texture_slot = static_cast<uint16_t>(mesh.materials[mesh.triangle_material[t]].texture + 1);
      d.tri[t].texture_slot = r.texture_slot;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2f& uv = mesh.uvs[mesh.indices[3 * t + k]];
        r.uv[2 * k] = uv.x();
        r.uv[2 * k + 1] = uv.y();
      }
    }
    d.texels.push_back(0xFFFFFFFFu);  // slot 0: white
    d.tex_offset.push_back(0);
    d.tex_width.push_back(1);
    d.tex_height.push_back(1);
    for (const auto& tex : mesh.textures) {
      d.tex_offset.push_back(static_cast<int32_t>(d.texels.size()));
      d.tex_width.push_back(tex.width);
      d.tex_height.push_back(tex.height);
      for (size_t i = 0; i < tex.rgb.size(); i += 3)
        d.texels.push_back(tex.rgb[i] | (tex.rgb[i + 1] << 8) | (tex.rgb[i + 2] << 16) | (255u << 24));
    }
    for (TriShadeTex& r : d.tri_tex) {
      r.tex_offset = d.tex_offset[r.texture_slot];
      r.tex_width = d.tex_width[r.texture_slot];
      r.tex_height = d.tex_height[r.texture_slot];
    }
  }

  // Embree: one triangle geometry over our buffers, high-quality BVH (built once, queried for millions of rays).
  RTCDevice dev = d.device->handle();
  d.scene = rtcNewScene(dev);
  int flags = RTC_SCENE_FLAG_NONE;
  if (options.robust) flags |= RTC_SCENE_FLAG_ROBUST;
  if (options.compact) flags |= RTC_SCENE_FLAG_COMPACT;
  rtcSetSceneFlags(d.scene, static_cast<RTCSceneFlags>(flags));
  rtcSetSceneBuildQuality(d.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, d.vertices.data(), 0,
                             4 * sizeof(float), nv);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, d.indices.data(), 0,
                             3 * sizeof(uint32_t), nt);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(d.scene, geom, 0);
  rtcReleaseGeometry(geom);
  rtcCommitScene(d.scene);
  d.device->check(("render scene " + d.source).c_str());
  d.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

const std::string& RenderScene::source() const { return data_->source; }
size_t RenderScene::triangle_count() const { return data_->indices.size() / 3; }
size_t RenderScene::material_count() const { return data_->material_count; }
Eigen::Vector3f RenderScene::bounds_min() const { return data_->bounds_min; }
Eigen::Vector3f RenderScene::bounds_max() const { return data_->bounds_max; }
double RenderScene::build_ms() const { return data_->build_ms; }

}  // namespace ans::render
