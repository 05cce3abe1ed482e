// The scene loader (server/scene/loader.h) on mutated small meshes: the first byte picks the format (glb, obj,
// ply), the rest is the file. In process (LoadOptions::isolate = false), so that libFuzzer sees the coverage and
// the crashes of assimp and of what ans does with whatever assimp returns; ans itself runs assimp in a child, where
// a crash of assimp's is one error (docs/RELIABILITY.md).
#include "server/scene/exporter.h"
#include "server/scene/loader.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/server/sim/test_scenes.h"

namespace {
const char* const kExtensions[] = {".glb", ".obj", ".ply"};
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto path = ans::fuzz::scratch_file({data + 1, size - 1}, kExtensions[data[0] % 3]);
  ans::fuzz::accept_errors([&] {
    ans::scene::LoadOptions o;
    o.isolate = false;
    const ans::scene::Mesh m = ans::scene::load_mesh(path, o);
    (void)m;
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  auto put = [&](std::uint8_t format, const std::string& file) {
    const std::string bytes = std::string(1, static_cast<char>(format)) + file;
    emit(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  };
  const auto glb = std::filesystem::temp_directory_path() / ("ans-fuzz-seed-" + std::to_string(::getpid()) + ".glb");
  ans::scene::export_glb(ans::sim::testing::box_room(3.0f, 2.0f), glb);
  put(0, ans::fuzz::read_bytes(glb));
  std::filesystem::remove(glb);
  put(1,
      "o floor\nv 0 0 0\nv 3 0 0\nv 3 0 -2\nv 0 0 -2\nv 0 1 0\nv 3 1 0\nvn 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
      "usemtl floor_wood\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/2/1\no wall\nf 1 2 6\nf 1 6 5\n");
  put(2,
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\n"
      "property list uchar int vertex_indices\nend_header\n0 0 0 200 10 10\n3 0 0 10 200 10\n3 2 0 10 10 200\n"
      "0 2 0 90 90 90\n3 0 1 2\n3 0 2 3\n");
}
