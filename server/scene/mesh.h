#pragma once
// The immutable description of an indoor scene as triangles, in the ans world frame: z up, metres.
// Loaded once (assimp or the procedural generator) and shared read-only by every renderer scene and environment.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace ans::scene {

// RGB8, row-major, top row first (as image files store it).
struct Texture {
  std::string name;  // file name or "*N" for an embedded texture
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
};

struct Material {
  std::string name;                                  // e.g. floor_carpet, wall_paint, furniture_table
  Eigen::Vector3f base_color{0.8f, 0.8f, 0.8f};      // linear 0..1, multiplies vertex colour and texture
  int texture = -1;                                  // index into Mesh::textures, -1 = none
};

struct Mesh {
  std::vector<Eigen::Vector3f> positions;  // world frame, metres
  std::vector<Eigen::Vector3f> colors;     // per vertex 0..1; empty = white
  std::vector<Eigen::Vector2f> uvs;        // per vertex; empty = no texture coordinates. OpenGL/assimp convention:
                                           // v = 0 is the image's bottom row (row = (1 - v) * height); they may
                                           // exceed [0, 1] and then repeat (generated scenes use metric UVs)
  std::vector<uint32_t> indices;           // 3 per triangle
  std::vector<uint32_t> triangle_material; // one per triangle, index into materials
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::string source;                      // file path or "procedural:<id>", for messages

  size_t triangle_count() const { return indices.size() / 3; }
  Eigen::Vector3f bounds_min() const;
  Eigen::Vector3f bounds_max() const;
  // Appends `other`, remapping its materials and textures (materials with equal names are merged).
  void append(const Mesh& other);
};

}  // namespace ans::scene
