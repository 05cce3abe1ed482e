// Scene manifests (server/scene/manifest.h): what --scenes DIR reads first. Bytes as DIR/manifest.json.
#include "server/scene/manifest.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ans::fuzz::scratch_file({data, size}, "-manifest.json");
  ans::fuzz::accept_errors([&] { (void)ans::scene::read_manifest(path); });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  const std::string s = R"({"split": "val", "seed": 7, "generator": {"count": 2},
 "scenes": [{"scene_id": "val-000", "file": "val-000.glb", "size_class": "small", "explorable_area_m2": 31.5},
            {"scene_id": "val-001", "file": "sub/val-001.obj", "size_class": "large"}]})";
  emit(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}
