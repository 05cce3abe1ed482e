#pragma once
// Loading indoor meshes through assimp (.glb/.gltf, .obj+.mtl, .ply, .fbx, .dae, .stl, ... anything assimp reads)
// into the ans world frame: z up, metres. See frames.h for the axis mapping (y-up files: world = (x, -z, y)).
//
// What is kept: positions, per-vertex colours (first set), UVs (first set), material names, base colours (glTF base
// colour factor, else classic diffuse) and the base-colour/diffuse texture (embedded compressed PNG/JPG, embedded
// uncompressed texels, or an external file relative to the model). Everything else (normals, lights, cameras,
// animation, points and lines) is dropped.
//
// Bad input: an unreadable or corrupt file or a mesh without triangles -> ans::Error naming the file and the reason;
// assimp runs in a child process (isolate), so a file that crashes it (e.g. a cyclic IFC placement overflows its
// stack) or hangs it past import_timeout_s is such an error too, not the end of the server;
// a missing or undecodable texture -> one warning naming it, the material keeps its base colour; NaN/Inf or
// degenerate (zero-area) triangles -> dropped, with one warning giving the count.
#include <filesystem>
#include <string_view>
#include <vector>

#include "server/scene/frames.h"
#include "server/scene/mesh.h"

namespace ans::scene {

UpAxis parse_up_axis(std::string_view name);  // "y" | "z"; throws ans::Error otherwise
const char* to_string(UpAxis axis);

struct LoadOptions {
  UpAxis up_axis = UpAxis::Y;  // the file's up axis; glTF (and thus habitat's Gibson/MP3D .glb) is y-up
  double unit_scale = 1.0;     // file units -> metres (0.01 for centimetre files, 0.0254 for inches)
  bool load_textures = true;   // false: keep UVs and base colours, skip image decoding (faster for geometry-only use)
  bool isolate = true;         // import in a forked child (crash / hang -> ans::Error); false: in this process
  double import_timeout_s = 600.0;  // isolated imports are stopped after this (0 = no limit); 3 M triangles take ~1 min
  void validate() const;
};

Mesh load_mesh(const std::filesystem::path& path, const LoadOptions& options = {});

namespace detail {
// The isolated import without load_mesh's checks of inputs known to hang assimp (for tests of the timeout).
Mesh import_isolated(const std::filesystem::path& path, const LoadOptions& options);
}  // namespace detail


}  // namespace ans::scene
