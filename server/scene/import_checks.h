#pragma once
// Inputs that make assimp 5.2 loop forever or fail obscurely are refused, named, before assimp sees them (found by
// tests/fuzz/mesh_loader_fuzz and on real files; docs/RELIABILITY.md "Fuzzing").
#include <filesystem>

namespace ans::scene {

// Throws ans::Error "cannot load mesh FILE: ..." for a .glb without the glTF magic, a PLY (or a file that starts
// like one) whose header breaks the PLY grammar, and an IFC that is not IFC2X3.
void check_before_import(const std::filesystem::path& path);

}  // namespace ans::scene
