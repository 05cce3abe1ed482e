#include "server/scene/loader.h"

#include <cctype>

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

bool decode_embedded(const aiTexture& tex, Texture& out) {
  if (tex.mHeight == 0) {  // compressed: mWidth bytes of a PNG/JPG/... file
    const cv::Mat buf(1, static_cast<int>(tex.mWidth), CV_8U, const_cast<aiTexel*>(tex.pcData));
    return to_texture(cv::imdecode(buf, cv::IMREAD_UNCHANGED), out);
  }
  out.width = static_cast<int>(tex.mWidth);
  out.height = static_cast<int>(tex.mHeight);
  const size_t n = static_cast<size_t>(out.width) * out.height;
  out.rgb.resize(n * 3);
  for (size_t i = 0; i < n; ++i) {
    out.rgb[3 * i] = tex.pcData[i].r;
    out.rgb[3 * i + 1] = tex.pcData[i].g;
    out.rgb[3 * i + 2] = tex.pcData[i].b;
  }
  return true;
}

class TextureCache {
 public:
  TextureCache(const aiScene& scene, const fs::path& model, Mesh& mesh) : scene_(scene), model_(model), mesh_(mesh) {}

  // Index into mesh.textures, or -1 (warned once per path) when the texture cannot be read.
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
    if (const aiTexture* emb = scene_.GetEmbeddedTexture(ref.c_str())) {
      tex.name = ref;
      if (!decode_embedded(*emb, tex)) {
        log::warn("scene", model_.string(), ": cannot decode embedded texture ", ref, "; using the base colour");
        return -1;
      }
    } else {
      std::string rel = ref;
      std::replace(rel.begin(), rel.end(), '\\', '/');  // Windows-authored .mtl files
      fs::path file = fs::path(rel).is_absolute() ? fs::path(rel) : model_.parent_path() / rel;
      tex.name = ref;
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

  const aiScene& scene_;
  fs::path model_;
  Mesh& mesh_;
  std::unordered_map<std::string, int> cache_;
};

Material convert_material(const aiMaterial& m, unsigned index, TextureCache* textures) {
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
  if (textures) {
    for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE}) {
      aiString path;
      if (m.GetTextureCount(type) > 0 && m.GetTexture(type, 0, &path) == AI_SUCCESS && path.length > 0) {
        out.texture = textures->get(path.C_Str());
        break;
      }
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

}  // namespace

namespace {
// Inputs that make assimp 5.2 loop forever instead of failing are refused before it sees them (found by
// tests/fuzz/mesh_loader_fuzz; docs/RELIABILITY.md "Fuzzing"): its PLY reader spins on a header that never ends or
// has a line it does not know (an unknown property type), so a PLY header must follow the PLY grammar.
void check_ply_header(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string what = "cannot load mesh " + path.string() + ": ";
  static const std::set<std::string> kTypes = {"char",  "uchar",  "short", "ushort", "int",    "uint",
                                               "float", "double", "int8",  "uint8",  "int16",  "uint16",
                                               "int32", "uint32", "float32", "float64"};
  std::string line;
  std::size_t bytes = 0;
  for (int n = 1; std::getline(in, line); ++n) {
    bytes += line.size() + 1;
    require(bytes <= 64 * 1024, what + "its PLY header has no end_header in the first 64 KiB");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    require(std::all_of(line.begin(), line.end(), [](unsigned char c) { return c == '\t' || (c >= 0x20 && c < 0x7f); }),
            what + "PLY header line " + std::to_string(n) + " has a control or non-ASCII character");
    std::istringstream words(line);
    std::vector<std::string> w{std::istream_iterator<std::string>(words), std::istream_iterator<std::string>()};
    const std::string at = what + "PLY header line " + std::to_string(n) + ": ";
    if (n == 1) {
      require(line == "ply", what + "not a PLY file (its first line is not 'ply')");  // assimp: any case
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      require(w.size() == 1, what + "PLY header line " + std::to_string(n) + ": 'end_header' must stand alone");
      return;
    }
    if (w[0] == "format") {
      require(w.size() == 3 && (w[1] == "ascii" || w[1] == "binary_little_endian" || w[1] == "binary_big_endian"),
              at + "expected 'format ascii|binary_little_endian|binary_big_endian VERSION'");
    } else if (w[0] == "element") {
      require(w.size() == 3 && !w[2].empty() && std::all_of(w[2].begin(), w[2].end(), ::isdigit),
              at + "expected 'element NAME COUNT'");
    } else if (w[0] == "property") {
      const bool list = w.size() == 5 && w[1] == "list" && kTypes.count(w[2]) && kTypes.count(w[3]);
      require(list || (w.size() == 3 && kTypes.count(w[1])), at + "unknown property '" + line.substr(0, 80) + "'");
    } else {
      require(false, at + "unknown keyword '" + w[0].substr(0, 40) + "'");
    }
  }
  require(false, what + "its PLY header has no end_header");
}

// assimp picks its PLY reader by the extension, or, when the extension's importer declines the file (a .glb
// without the glTF magic), by content with "ply" near the start, case-insensitively. So: a .glb must be binary
// glTF, and a .ply, or a file that starts like one, must have a well-formed PLY header.
void check_known_assimp_hangs(const fs::path& path) {
  auto lower = [](std::string x) {
    std::transform(x.begin(), x.end(), x.begin(), [](unsigned char c) { return std::tolower(c); });
    return x;
  };
  const std::string ext = lower(path.extension().string());
  char magic[4] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(magic, 4);
  const std::string head(magic, static_cast<std::size_t>(in.gcount()));
  if (ext == ".glb")
    require(head == "glTF", "cannot load mesh " + path.string() + ": not a binary glTF file (no 'glTF' magic)");
  if (ext == ".ply" || lower(head.substr(0, 3)) == "ply") check_ply_header(path);
}
}  // namespace

Mesh load_mesh(const fs::path& path, const LoadOptions& options) {
  options.validate();
  std::error_code ec;
  require(fs::is_regular_file(path, ec), "cannot read mesh file " + path.string() + ": no such file");
  check_known_assimp_hangs(path);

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
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (!scene) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw Error("cannot load mesh " + path.string() + ": " + (why.empty() ? "unknown assimp error" : why));
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw Error("cannot load mesh " + path.string() + ": assimp marked the scene incomplete");

  Mesh mesh;
  mesh.source = path.string();
  TextureCache textures(*scene, path, mesh);
  mesh.materials.reserve(scene->mNumMaterials);
  for (unsigned i = 0; i < scene->mNumMaterials; ++i)
    mesh.materials.push_back(convert_material(*scene->mMaterials[i], i, options.load_textures ? &textures : nullptr));
  if (mesh.materials.empty()) mesh.materials.push_back(Material{"default", {0.8f, 0.8f, 0.8f}, -1});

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
  }

  const size_t dropped = clean_geometry(mesh);
  if (dropped > 0) log::warn("scene", path.string(), ": dropped ", dropped, " degenerate or non-finite triangle(s)");
  if (mesh.triangle_count() == 0) throw Error("mesh " + path.string() + " has no (valid) triangles");
  log::debug("scene", path.string(), ": ", mesh.triangle_count(), " triangles, ", mesh.materials.size(), " materials, ",
             mesh.textures.size(), " textures");
  return mesh;
}


}  // namespace ans::scene
