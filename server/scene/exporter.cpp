#include "server/scene/exporter.h"

#include <assimp/material.h>
#include <assimp/scene.h>

#include <assimp/Exporter.hpp>
#include <cstring>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace ans::scene {

namespace fs = std::filesystem;

namespace {

aiTexture* encode_png(const Texture& t, const fs::path& path) {
  require(t.width > 0 && t.height > 0 && t.rgb.size() == static_cast<size_t>(t.width) * t.height * 3,
          "cannot export " + path.string() + ": texture '" + t.name + "' has inconsistent size");
  const cv::Mat rgb(t.height, t.width, CV_8UC3, const_cast<uint8_t*>(t.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> png;
  require(cv::imencode(".png", bgr, png), "cannot export " + path.string() + ": PNG encoding failed");
  auto* tex = new aiTexture();
  tex->mWidth = static_cast<unsigned>(png.size());
  tex->mHeight = 0;  // compressed
  std::strncpy(tex->achFormatHint, "png", HINTMAXTEXTURELEN - 1);
  // aiTexture frees pcData as aiTexel[]; allocate the bytes that way.
  const size_t texels = (png.size() + sizeof(aiTexel) - 1) / sizeof(aiTexel);
  tex->pcData = new aiTexel[texels];
  std::memcpy(tex->pcData, png.data(), png.size());
  tex->mFilename = aiString(t.name);
  return tex;
}

aiMaterial* convert(const Material& m, size_t n_textures) {
  auto* out = new aiMaterial();
  const aiString name(m.name);
  out->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor4D c(m.base_color.x(), m.base_color.y(), m.base_color.z(), 1.0f);
  out->AddProperty(&c, 1, AI_MATKEY_BASE_COLOR);
  out->AddProperty(&c, 1, AI_MATKEY_COLOR_DIFFUSE);
  if (m.texture >= 0 && static_cast<size_t>(m.texture) < n_textures) {
    const aiString ref("*" + std::to_string(m.texture));
    const int wrap = aiTextureMapMode_Wrap;  // generated UVs are metric and repeat
    for (aiTextureType type : {aiTextureType_DIFFUSE, aiTextureType_BASE_COLOR}) {
      out->AddProperty(&ref, AI_MATKEY_TEXTURE(type, 0));
      out->AddProperty(&wrap, 1, AI_MATKEY_MAPPINGMODE_U(type, 0));
      out->AddProperty(&wrap, 1, AI_MATKEY_MAPPINGMODE_V(type, 0));
    }
  }
  return out;
}

}  // namespace

void export_glb(const Mesh& mesh, const fs::path& path, UpAxis file_up_axis) {
  require(mesh.triangle_count() > 0, "cannot export " + path.string() + ": the mesh has no triangles");
  require(mesh.triangle_material.size() == mesh.triangle_count(),
          "cannot export " + path.string() + ": triangle_material size differs from the triangle count");
  const size_t n_mat = std::max<size_t>(1, mesh.materials.size());
  const bool has_colors = mesh.colors.size() == mesh.positions.size() && !mesh.colors.empty();
  const bool has_uvs = mesh.uvs.size() == mesh.positions.size() && !mesh.uvs.empty();

  // One assimp mesh per material (assimp's model); vertices are re-indexed per mesh.
  std::vector<std::vector<uint32_t>> tris(n_mat);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t m = mesh.triangle_material[t];
    require(m < n_mat, "cannot export " + path.string() + ": triangle " + std::to_string(t) + " has material " +
                           std::to_string(m) + " of " + std::to_string(n_mat));
    tris[m].push_back(static_cast<uint32_t>(t));
  }

  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("root");
  scene->mNumMaterials = static_cast<unsigned>(n_mat);
  scene->mMaterials = new aiMaterial*[n_mat];
  for (size_t m = 0; m < n_mat; ++m)
    scene->mMaterials[m] =
        convert(m < mesh.materials.size() ? mesh.materials[m] : Material{"default"}, mesh.textures.size());
  if (!mesh.textures.empty()) {
    scene->mNumTextures = static_cast<unsigned>(mesh.textures.size());
    scene->mTextures = new aiTexture*[mesh.textures.size()]();
    for (size_t k = 0; k < mesh.textures.size(); ++k) scene->mTextures[k] = encode_png(mesh.textures[k], path);
  }

  std::vector<aiMesh*> meshes;
  std::vector<uint32_t> local(mesh.positions.size(), UINT32_MAX);
  for (size_t m = 0; m < n_mat; ++m) {
    if (tris[m].empty()) continue;
    std::vector<uint32_t> verts;
    for (uint32_t t : tris[m])
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.indices.at(3 * t + k);
        require(v < mesh.positions.size(), "cannot export " + path.string() + ": vertex index out of range");
        if (local[v] == UINT32_MAX) local[v] = static_cast<uint32_t>(verts.size()), verts.push_back(v);
      }
    auto* am = new aiMesh();
    am->mMaterialIndex = static_cast<unsigned>(m);
    am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    am->mNumVertices = static_cast<unsigned>(verts.size());
    am->mVertices = new aiVector3D[verts.size()];
    if (has_colors) am->mColors[0] = new aiColor4D[verts.size()];
    if (has_uvs) {
      am->mTextureCoords[0] = new aiVector3D[verts.size()];
      am->mNumUVComponents[0] = 2;
    }
    for (size_t i = 0; i < verts.size(); ++i) {
      const Eigen::Vector3f p =
          file_up_axis == UpAxis::Y ? world_to_y_up(mesh.positions[verts[i]]) : mesh.positions[verts[i]];
      am->mVertices[i] = aiVector3D(p.x(), p.y(), p.z());
      if (has_colors) {
        const Eigen::Vector3f& c = mesh.colors[verts[i]];
        am->mColors[0][i] = aiColor4D(c.x(), c.y(), c.z(), 1.0f);
      }
      if (has_uvs) am->mTextureCoords[0][i] = aiVector3D(mesh.uvs[verts[i]].x(), mesh.uvs[verts[i]].y(), 0.0f);
    }
    am->mNumFaces = static_cast<unsigned>(tris[m].size());
    am->mFaces = new aiFace[tris[m].size()];
    for (size_t f = 0; f < tris[m].size(); ++f) {
      aiFace& face = am->mFaces[f];
      face.mNumIndices = 3;
      face.mIndices = new unsigned[3];
      for (int k = 0; k < 3; ++k) face.mIndices[k] = local[mesh.indices[3 * tris[m][f] + k]];
    }
    for (uint32_t v : verts) local[v] = UINT32_MAX;
    meshes.push_back(am);
  }
  scene->mNumMeshes = static_cast<unsigned>(meshes.size());
  scene->mMeshes = new aiMesh*[meshes.size()];
  std::copy(meshes.begin(), meshes.end(), scene->mMeshes);
  scene->mRootNode->mNumMeshes = scene->mNumMeshes;
  scene->mRootNode->mMeshes = new unsigned[scene->mNumMeshes];
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) scene->mRootNode->mMeshes[i] = i;

  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  Assimp::Exporter exporter;
  if (exporter.Export(scene.get(), "glb2", path.string()) != AI_SUCCESS)
    throw Error("cannot export " + path.string() + ": " + exporter.GetErrorString());
}

}  // namespace ans::scene
