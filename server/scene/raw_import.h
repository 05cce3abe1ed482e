#pragma once
// What the import child (loader.cpp, LoadOptions::isolate) sends its parent over a pipe: the geometry, the
// materials with their texture references, and the embedded images, as plain bytes (same machine, same layout).
#include <filesystem>
#include <string>
#include <vector>

#include "server/scene/mesh.h"

namespace ans::scene {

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

std::string to_bytes(const RawImport& raw);
// Throws ans::Error naming the file when the bytes are truncated or malformed.
RawImport from_bytes(const std::string& bytes, const std::filesystem::path& path);

}  // namespace ans::scene
