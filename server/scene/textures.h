#pragma once
// Small procedural textures (64x64 RGB8, tileable) for generated scenes, embedded into the exported .glb.
#include <Eigen/Core>

#include "common/rng.h"
#include "server/scene/mesh.h"

namespace ans::scene {

enum class TexturePattern { Wood, Tile, Carpet, Brick, Plaster, Fabric, Rug };

// `tint` is the dominant colour (0..1); the pattern varies around it. Deterministic for the rng state.
Texture make_texture(TexturePattern pattern, const Eigen::Vector3f& tint, Rng& rng, int size = 64);

}  // namespace ans::scene
