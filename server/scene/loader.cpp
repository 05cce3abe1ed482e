#include "server/scene/loader.h"

#include <cctype>
#include <cstring>
#include <type_traits>

#include <fstream>
#include <stdexcept>
#include <vector>
#include <iterator>
#include <sstream>
#include <set>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "common/error.h"
#include "common/log.h"
#include "common/process.h"
#include "server/scene/import_checks.h"
#include "server/scene/raw_import.h"

// assimp 5.2 as Debian builds it aborts the whole process on a failed internal assertion (ai_assert), e.g. in its
// triangulation of a malformed glTF (found by tests/fuzz/mesh_loader_fuzz). This definition interposes the
// library's (libassimp calls it through the PLT; the executables export it, server/scene/CMakeLists.txt): the
// failure becomes an exception, which Importer::ReadFile swallows into a failed import, so a bad mesh is one
// error line instead of a dead server.
namespace Assimp {
void aiAssertViolation(const char* failed, const char* file, int line) {
  throw std::runtime_error(std::string("assimp assertion '") + failed + "' failed at " + file + ":" +
                           std::to_string(line));
}
}  // namespace Assimp

namespace ans::scene {

namespace fs = std::filesystem;

UpAxis parse_up_axis(std::string_view name) {
  if (name == "y" || name == "Y") return UpAxis::Y;
  if (name == "z" || name == "Z") return UpAxis::Z;
  throw Error("unknown up axis '" + std::string(name) + "' (expected y or z)");
}

const char* to_string(UpAxis axis) { return axis == UpAxis::Y ? "y" : "z"; }

void LoadOptions::validate() const {
  require(std::isfinite(unit_scale) && unit_scale > 0.0,
          "LoadOptions: unit_scale must be a positive finite number, got " + std::to_string(unit_scale));
  require(std::isfinite(import_timeout_s) && import_timeout_s >= 0.0,
          "LoadOptions: import_timeout_s must be >= 0 (0 = no limit), got " + std::to_string(import_timeout_s));
}

namespace {

// OpenCV images (BGR or BGRA or grey, 8 or 16 bit) -> RGB8 Texture.
bool to_texture(const cv::Mat& image, Texture& out) {
  if (image.empty()) return false;
  cv::Mat img8;
  if (image.depth() == CV_8U)
    img8 = image;
  else if (image.depth() == CV_16U)
    image.convertTo(img8, CV_8U, 1.0 / 257.0);
  else
    image.convertTo(img8, CV_8U, 255.0);
  cv::Mat rgb;
  switch (img8.channels()) {
    case 1: cv::cvtColor(img8, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(img8, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(img8, rgb, cv::COLOR_BGRA2RGB); break;
    default: return false;
  }
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.rgb.resize(static_cast<size_t>(rgb.cols) * rgb.rows * 3);
  for (int r = 0; r < rgb.rows; ++r)
    std::copy_n(rgb.ptr<uint8_t>(r), static_cast<size_t>(rgb.cols) * 3,
                out.rgb.data() + static_cast<size_t>(r) * rgb.cols * 3);
  return true;
}

EmbeddedImage copy_embedded(const aiTexture& tex, const std::string& ref) {
  EmbeddedImage e;
  e.ref = ref;
  if (tex.mHeight == 0) {  // compressed: mWidth bytes of a PNG/JPG/... file
    e.compressed.assign(reinterpret_cast<const char*>(tex.pcData), tex.mWidth);
    return e;
  }
  Texture& out = e.texels;
  out.name = ref;
  out.width = static_cast<int>(tex.mWidth);
  out.height = static_cast<int>(tex.mHeight);
  const size_t n = static_cast<size_t>(out.width) * out.height;
  out.rgb.resize(n * 3);
  for (size_t i = 0; i < n; ++i) {
    out.rgb[3 * i] = tex.pcData[i].r;
    out.rgb[3 * i + 1] = tex.pcData[i].g;
    out.rgb[3 * i + 2] = tex.pcData[i].b;
  }
  return e;
}

// Decodes each texture once (embedded, or a file relative to the model) into mesh.textures.
class TextureCache {
 public:
  TextureCache(const RawImport& raw, const fs::path& model, Mesh& mesh) : raw_(raw), model_(model), mesh_(mesh) {}

  // Index into mesh.textures, or -1 (warned once per reference) when the texture cannot be read.
  int get(const std::string& ref) {
    auto it = cache_.find(ref);
    if (it != cache_.end()) return it->second;
    const int idx = load(ref);
    cache_.emplace(ref, idx);
    return idx;
  }

 private:
  int load(const std::string& ref) {
    Texture tex;
    tex.name = ref;
    const auto emb = std::find_if(raw_.embedded.begin(), raw_.embedded.end(),
                                  [&](const EmbeddedImage& e) { return e.ref == ref; });
    if (emb != raw_.embedded.end()) {
      bool ok = false;
      if (emb->compressed.empty()) {
        tex = emb->texels;
        ok = tex.width > 0 && tex.height > 0;
      } else {
        const cv::Mat buf(1, static_cast<int>(emb->compressed.size()), CV_8U,
                          const_cast<char*>(emb->compressed.data()));
        ok = to_texture(cv::imdecode(buf, cv::IMREAD_UNCHANGED), tex);
      }
      if (!ok) {
        log::warn("scene", model_.string(), ": cannot decode embedded texture ", ref, "; using the base colour");
        return -1;
      }
    } else {
      std::string rel = ref;
      std::replace(rel.begin(), rel.end(), '\\', '/');  // Windows-authored .mtl files
      fs::path file = fs::path(rel).is_absolute() ? fs::path(rel) : model_.parent_path() / rel;
      std::error_code ec;
      if (!fs::is_regular_file(file, ec)) {
        log::warn("scene", model_.string(), ": texture file ", file.string(), " not found; using the base colour");
        return -1;
      }
      if (!to_texture(cv::imread(file.string(), cv::IMREAD_UNCHANGED), tex)) {
        log::warn("scene", model_.string(), ": cannot decode texture file ", file.string(), "; using the base colour");
        return -1;
      }
    }
    mesh_.textures.push_back(std::move(tex));
    return static_cast<int>(mesh_.textures.size()) - 1;
  }

  const RawImport& raw_;
  fs::path model_;
  Mesh& mesh_;
  std::unordered_map<std::string, int> cache_;
};

// The material, and its base-colour texture reference (or "").
Material convert_material(const aiMaterial& m, unsigned index, std::string& texture_ref) {
  Material out;
  aiString name;
  if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length > 0)
    out.name = name.C_Str();
  else
    out.name = "material_" + std::to_string(index);
  aiColor4D c;
  if (m.Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS || m.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
    out.base_color = Eigen::Vector3f(c.r, c.g, c.b).cwiseMax(0.0f).cwiseMin(1.0f);
    if (!out.base_color.allFinite()) out.base_color = Material{}.base_color;
  }
  texture_ref.clear();
  for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
    aiString path;
    if (m.GetTextureCount(type) > 0 && m.GetTexture(type, 0, &path) == AI_SUCCESS && path.length > 0) {
      texture_ref = path.C_Str();
      break;
    }
  }
  return out;
}

// Drops non-finite and zero-area triangles and vertices no triangle uses.
size_t clean_geometry(Mesh& mesh) {
  const size_t nt = mesh.triangle_count();
  std::vector<uint32_t> keep_idx;
  std::vector<uint32_t> keep_mat;
  keep_idx.reserve(mesh.indices.size());
  keep_mat.reserve(nt);
  size_t dropped = 0;
  for (size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3f& a = mesh.positions[mesh.indices[3 * t]];
    const Eigen::Vector3f& b = mesh.positions[mesh.indices[3 * t + 1]];
    const Eigen::Vector3f& c = mesh.positions[mesh.indices[3 * t + 2]];
    const float area2 = (b - a).cross(c - a).norm();
    if (!a.allFinite() || !b.allFinite() || !c.allFinite() || !(area2 > 1e-12f)) {
      ++dropped;
      continue;
    }
    keep_idx.insert(keep_idx.end(), {mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]});
    keep_mat.push_back(mesh.triangle_material[t]);
  }
  // Compact vertices so bounds and vertex counts reflect only what is rendered.
  std::vector<uint32_t> remap(mesh.positions.size(), UINT32_MAX);
  uint32_t next = 0;
  for (uint32_t& i : keep_idx) {
    if (remap[i] == UINT32_MAX) remap[i] = next++;
    i = remap[i];
  }
  auto compact = [&](auto& v) {
    if (v.empty()) return;
    std::remove_reference_t<decltype(v)> out(next);
    for (size_t i = 0; i < remap.size(); ++i)
      if (remap[i] != UINT32_MAX) out[remap[i]] = v[i];
    v.swap(out);
  };
  compact(mesh.positions);
  compact(mesh.colors);
  compact(mesh.uvs);
  mesh.indices.swap(keep_idx);
  mesh.triangle_material.swap(keep_mat);
  return dropped;
}

bool is_gltf(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".gltf" || ext == ".glb";
}

// KHR_texture_transform of the material's base-colour texture, applied to uvs[from..] as glTF defines it (in glTF's
// UV space, origin top-left: uv' = offset + R(rotation) (scale * uv)). assimp 5.2 stores it as an aiUVTransform
// after a change of coordinates (glTF2Importer.cpp); that change is undone here to recover the file's values.
void apply_gltf_texture_transform(const aiMaterial& m, std::vector<Eigen::Vector2f>& uvs, std::size_t from) {
  aiUVTransform t;
  bool found = false;
  for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE})
    if (m.Get(AI_MATKEY_UVTRANSFORM(type, 0), t) == AI_SUCCESS) {
      found = true;
      break;
    }
  if (!found) return;
  const double sx = t.mScaling.x, sy = t.mScaling.y, rotation = -t.mRotation;
  const double c = std::cos(rotation), s = std::sin(rotation);
  const double ox = t.mTranslation.x - 0.5 * sx * (-c + s + 1.0);
  const double oy = -(t.mTranslation.y - 0.5 * sy * (s + c - 1.0) - 1.0 + sy);
  if (!std::isfinite(ox + oy + sx + sy + c + s)) return;
  for (std::size_t i = from; i < uvs.size(); ++i) {
    const double u = sx * uvs[i].x(), v = sy * (1.0 - uvs[i].y());  // glTF's v, scaled
    const double gu = ox + c * u - s * v, gv = oy + s * u + c * v;
    uvs[i] = Eigen::Vector2f(static_cast<float>(gu), static_cast<float>(1.0 - gv));
  }
}

// The assimp part of the import: what may crash or hang on a malformed file, so it runs in a child process
// (LoadOptions::isolate). No logging here (the child has no logger thread's locks); warnings come from finish().
RawImport import_with_assimp(const fs::path& path, const LoadOptions& options) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Everything we do not use is removed before post-processing, which makes large scans faster to import.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_ANIMATIONS | aiComponent_BONEWEIGHTS |
                                                          aiComponent_LIGHTS | aiComponent_CAMERAS);
  // No aiProcess_FindInvalidData: it deletes a whole sub-mesh for one NaN vertex (measured with assimp 5.2);
  // clean_geometry() drops just the bad triangles instead, and non-finite UVs/colours are sanitised below.
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
                         aiProcess_SortByPType | aiProcess_RemoveComponent | aiProcess_ValidateDataStructure;
  // UV transforms (FBX, 3DS, ...) are baked into the UVs by assimp; glTF's KHR_texture_transform by ans (below):
  // assimp 5.2 maps its offset wrongly whenever the scale is not 1 (assimp/assimp#6804).
  const bool gltf = is_gltf(path);
  const aiScene* scene = importer.ReadFile(path.string(), gltf ? flags : flags | aiProcess_TransformUVCoords);
  if (!scene) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw Error("cannot load mesh " + path.string() + ": " + (why.empty() ? "unknown assimp error" : why));
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw Error("cannot load mesh " + path.string() + ": assimp marked the scene incomplete");

  RawImport raw;
  Mesh& mesh = raw.mesh;
  mesh.source = path.string();
  mesh.materials.reserve(scene->mNumMaterials);
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    std::string ref;
    mesh.materials.push_back(convert_material(*scene->mMaterials[i], i, ref));
    if (!options.load_textures) ref.clear();
    if (!ref.empty()) {
      const bool seen = std::any_of(raw.embedded.begin(), raw.embedded.end(),
                                    [&](const EmbeddedImage& e) { return e.ref == ref; });
      if (const aiTexture* emb = scene->GetEmbeddedTexture(ref.c_str()); emb != nullptr && !seen)
        raw.embedded.push_back(copy_embedded(*emb, ref));
    }
    raw.texture_refs.push_back(std::move(ref));
  }
  if (mesh.materials.empty()) {
    mesh.materials.push_back(Material{"default", {0.8f, 0.8f, 0.8f}, -1});
    raw.texture_refs.emplace_back();
  }

  bool any_colors = false, any_uvs = false;
  size_t nv = 0, nt = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& am = *scene->mMeshes[m];
    if (!(am.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    any_colors |= am.HasVertexColors(0);
    any_uvs |= am.HasTextureCoords(0);
    nv += am.mNumVertices;
    nt += am.mNumFaces;
  }
  mesh.positions.reserve(nv);
  if (any_colors) mesh.colors.reserve(nv);
  if (any_uvs) mesh.uvs.reserve(nv);
  mesh.indices.reserve(3 * nt);
  mesh.triangle_material.reserve(nt);

  const float s = static_cast<float>(options.unit_scale);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& am = *scene->mMeshes[m];
    if (!(am.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const auto base = static_cast<uint32_t>(mesh.positions.size());
    const uint32_t mat = am.mMaterialIndex < mesh.materials.size() ? am.mMaterialIndex : 0;
    for (unsigned v = 0; v < am.mNumVertices; ++v) {
      const aiVector3D& p = am.mVertices[v];
      Eigen::Vector3f q(p.x * s, p.y * s, p.z * s);
      mesh.positions.push_back(options.up_axis == UpAxis::Y ? y_up_to_world(q) : q);
      if (any_colors) {
        if (am.HasVertexColors(0)) {
          const aiColor4D& c = am.mColors[0][v];
          const Eigen::Vector3f col(c.r, c.g, c.b);
          mesh.colors.push_back(col.allFinite() ? Eigen::Vector3f(col.cwiseMax(0.0f).cwiseMin(1.0f))
                                                : Eigen::Vector3f::Ones());
        } else {
          mesh.colors.emplace_back(Eigen::Vector3f::Ones());
        }
      }
      if (any_uvs) {
        const Eigen::Vector2f uv = am.HasTextureCoords(0)
                                       ? Eigen::Vector2f(am.mTextureCoords[0][v].x, am.mTextureCoords[0][v].y)
                                       : Eigen::Vector2f::Zero();
        mesh.uvs.push_back(uv.allFinite() ? uv : Eigen::Vector2f::Zero());
      }
    }
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      const aiFace& face = am.mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) mesh.indices.push_back(base + face.mIndices[k]);
      mesh.triangle_material.push_back(mat);
    }
    if (gltf && any_uvs && am.HasTextureCoords(0) && am.mMaterialIndex < scene->mNumMaterials)
      apply_gltf_texture_transform(*scene->mMaterials[am.mMaterialIndex], mesh.uvs, base);
  }
  return raw;
}

// The parent's part: textures, cleaning, warnings.
Mesh finish(RawImport raw, const fs::path& path) {
  Mesh& mesh = raw.mesh;
  TextureCache textures(raw, path, mesh);
  for (std::size_t i = 0; i < mesh.materials.size(); ++i)
    if (!raw.texture_refs[i].empty()) mesh.materials[i].texture = textures.get(raw.texture_refs[i]);
  const size_t dropped = clean_geometry(mesh);
  if (dropped > 0) log::warn("scene", path.string(), ": dropped ", dropped, " degenerate or non-finite triangle(s)");
  if (mesh.triangle_count() == 0) throw Error("mesh " + path.string() + " has no (valid) triangles");
  log::debug("scene", path.string(), ": ", mesh.triangle_count(), " triangles, ", mesh.materials.size(), " materials, ",
             mesh.textures.size(), " textures");
  return std::move(raw.mesh);
}

}  // namespace

namespace detail {
Mesh import_isolated(const fs::path& path, const LoadOptions& options) {
  const std::string bytes = run_in_child([&] { return to_bytes(import_with_assimp(path, options)); },
                                         options.import_timeout_s, "cannot load mesh " + path.string(),
                                         "assimp crashed reading it: the file is malformed or uses a part of its "
                                         "format that assimp cannot read");
  return finish(from_bytes(bytes, path), path);
}
}  // namespace detail

Mesh load_mesh(const fs::path& path, const LoadOptions& options) {
  options.validate();
  std::error_code ec;
  require(fs::is_regular_file(path, ec), "cannot read mesh file " + path.string() + ": no such file");
  check_before_import(path);
  return options.isolate ? detail::import_isolated(path, options) : finish(import_with_assimp(path, options), path);
}

}  // namespace ans::scene
