#pragma once
// Writes a Mesh as binary glTF (.glb) through assimp's glb2 exporter: embedded PNG textures, base colours, vertex
// colours, UVs and material names. By default the file is y-up like glTF and habitat's Gibson/MP3D files
// (file = (x, z, -y) for world (x, y, z), see frames.h), so load_mesh(path) with its default up_axis y reads it back.
#include <filesystem>

#include "server/scene/frames.h"
#include "server/scene/mesh.h"

namespace ans::scene {

// Throws ans::Error naming the path when the mesh is empty or the file cannot be written.
void export_glb(const Mesh& mesh, const std::filesystem::path& path, UpAxis file_up_axis = UpAxis::Y);

}  // namespace ans::scene
