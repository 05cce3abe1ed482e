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

// What the import child sends back besides the geometry: each material's texture reference and the embedded
// images they name (compressed files are decoded by the parent: OpenCV's thread pool does not survive a fork).
struct EmbeddedImage {
  std::string ref;         // "*N" or the name assimp gives it
  std::string compressed;  // the PNG/JPG/... file's bytes; empty when `texels` holds the image
  Texture texels;          // uncompressed embedded texels, converted to RGB8
};

struct RawImport {
  Mesh mesh;                              // geometry and materials (texture -1), not yet cleaned
  std::vector<std::string> texture_refs;  // per material: its base-colour texture ("" = none)
  std::vector<EmbeddedImage> embedded;    // the embedded ones of those
};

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

// assimp 5.2 reads IFC2X3 only: an IFC4 file fails on its first entity whose fields changed (a message about
// "argument 9 to IfcSpace") or worse, so the schema is named instead. The header is in the first few KiB.
void check_ifc_schema(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(16 * 1024, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::transform(head.begin(), head.end(), head.begin(), [](unsigned char c) { return std::toupper(c); });
  const auto at = head.find("FILE_SCHEMA");
  if (at == std::string::npos) return;  // assimp will say what is wrong
  const auto open = head.find('\'', at), close = open == std::string::npos ? open : head.find('\'', open + 1);
  if (close == std::string::npos) return;
  const std::string schema = head.substr(open + 1, close - open - 1);
  require(schema.rfind("IFC2X3", 0) == 0, "cannot load mesh " + path.string() + ": it is " + schema +
                                               " and assimp reads IFC2X3 only; export it as IFC2X3, glTF or OBJ");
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
  if (ext == ".ifc") check_ifc_schema(path);
}
}  // namespace

namespace {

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

// The child's result on the pipe: sizes, then the plain bytes of each array (same machine, same layout).
class Bytes {
 public:
  template <class T>
  void put(const std::vector<T>& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain numbers, or Eigen vectors of them
    put_size(v.size());
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put(const std::string& x) {
    put_size(x.size());
    out_ += x;
  }
  void put(const Eigen::Vector3f& v) { out_.append(reinterpret_cast<const char*>(v.data()), sizeof(float) * 3); }
  void put_size(std::uint64_t n) { out_.append(reinterpret_cast<const char*>(&n), sizeof n); }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class Unbytes {
 public:
  Unbytes(const std::string& in, const std::string& what) : in_(in), what_(what) {}
  template <class T>
  void get(std::vector<T>& v) {
    const std::uint64_t n = get_size();
    need(n, sizeof(T));
    v.resize(n);
    std::memcpy(static_cast<void*>(v.data()), in_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  void get(std::string& x) {
    const std::uint64_t n = get_size();
    need(n, 1);
    x.assign(in_.data() + at_, n);
    at_ += n;
  }
  void get(Eigen::Vector3f& v) {
    need(3, sizeof(float));
    std::memcpy(v.data(), in_.data() + at_, sizeof(float) * 3);
    at_ += sizeof(float) * 3;
  }
  std::uint64_t get_size() {
    need(1, sizeof(std::uint64_t));
    std::uint64_t n = 0;
    std::memcpy(&n, in_.data() + at_, sizeof n);
    at_ += sizeof n;
    return n;
  }
  bool done() const { return at_ == in_.size(); }

 private:
  void need(std::uint64_t n, std::size_t each) const {
    if (n > (in_.size() - at_) / each) throw Error(what_ + ": the import child's result is truncated");
  }
  const std::string& in_;
  std::string what_;
  std::size_t at_ = 0;
};

std::string to_bytes(const RawImport& r) {
  Bytes b;
  const Mesh& m = r.mesh;
  b.put(m.positions);
  b.put(m.colors);
  b.put(m.uvs);
  b.put(m.indices);
  b.put(m.triangle_material);
  b.put_size(m.materials.size());
  for (std::size_t i = 0; i < m.materials.size(); ++i) {
    b.put(m.materials[i].name);
    b.put(m.materials[i].base_color);
    b.put(r.texture_refs[i]);
  }
  b.put_size(r.embedded.size());
  for (const EmbeddedImage& e : r.embedded) {
    b.put(e.ref);
    b.put(e.compressed);
    b.put_size(static_cast<std::uint64_t>(e.texels.width));
    b.put_size(static_cast<std::uint64_t>(e.texels.height));
    b.put(e.texels.rgb);
  }
  return b.take();
}

RawImport from_bytes(const std::string& bytes, const fs::path& path) {
  Unbytes u(bytes, "cannot load mesh " + path.string());
  RawImport r;
  Mesh& m = r.mesh;
  m.source = path.string();
  u.get(m.positions);
  u.get(m.colors);
  u.get(m.uvs);
  u.get(m.indices);
  u.get(m.triangle_material);
  const std::uint64_t nm = u.get_size();
  for (std::uint64_t i = 0; i < nm && !u.done(); ++i) {
    Material mat;
    u.get(mat.name);
    u.get(mat.base_color);
    std::string ref;
    u.get(ref);
    m.materials.push_back(std::move(mat));
    r.texture_refs.push_back(std::move(ref));
  }
  const std::uint64_t ne = u.get_size();
  for (std::uint64_t i = 0; i < ne && !u.done(); ++i) {
    EmbeddedImage e;
    u.get(e.ref);
    u.get(e.compressed);
    e.texels.name = e.ref;
    e.texels.width = static_cast<int>(u.get_size());
    e.texels.height = static_cast<int>(u.get_size());
    u.get(e.texels.rgb);
    r.embedded.push_back(std::move(e));
  }
  if (m.materials.size() != nm || r.embedded.size() != ne || !u.done())
    throw Error("cannot load mesh " + path.string() + ": the import child's result is malformed");
  return r;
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
  check_known_assimp_hangs(path);
  return options.isolate ? detail::import_isolated(path, options) : finish(import_with_assimp(path, options), path);
}

}  // namespace ans::scene
