// PointNav episode datasets in habitat-lab's format (server/scene/episodes.h), as .json and as .json.gz: the first
// byte picks the file name, so gzip framing and the JSON inside are both fuzzed.
#include <zlib.h>

#include "server/scene/episodes.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool gz = data[0] & 1;
  const auto path = ans::fuzz::scratch_file({data + 1, size - 1}, gz ? "-episodes.json.gz" : "-episodes.json");
  ans::fuzz::accept_errors([&] { (void)ans::scene::read_episodes(path); });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  const std::string json = R"({"episodes": [{"episode_id": "0", "scene_id": "data/scene_datasets/gibson/Allensville.glb",
  "start_position": [1.0, 0.1, -2.0], "start_rotation": [0, 0.7071, 0, 0.7071],
  "info": {"geodesic_distance": 5.2}, "goals": [{"position": [3.0, 0.1, 1.0], "radius": null}],
  "shortest_paths": null, "start_room": null}]})";
  const std::string plain = std::string(1, '\0') + json;
  emit(reinterpret_cast<const std::uint8_t*>(plain.data()), plain.size());
  // gzip framing (windowBits 15 + 16)
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::string out(1, '\1');
  out.resize(1 + deflateBound(&z, json.size()));
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(json.data()));
  z.avail_in = static_cast<uInt>(json.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data() + 1);
  z.avail_out = static_cast<uInt>(out.size() - 1);
  deflate(&z, Z_FINISH);
  out.resize(1 + z.total_out);
  deflateEnd(&z);
  emit(reinterpret_cast<const std::uint8_t*>(out.data()), out.size());
}
