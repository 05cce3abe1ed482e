#pragma once
// A synthetic indoor-like scene for renderer benchmarks that need no scene files: a 14 x 10 x 2.6 m shell (floor,
// ceiling, outer walls), 6 partition walls and 40 furniture boxes, every face split into s x s quads so the whole
// scene has about target_triangles triangles. Vertex colours on; deterministic for a seed. Not a navigable home
// (that is `ans scenes generate`): it exists to measure throughput against triangle count.
#include <cstdint>

#include "server/scene/mesh.h"

namespace ans::render {

scene::Mesh tessellated_bench_scene(int target_triangles, uint64_t seed = 7);

}  // namespace ans::render
