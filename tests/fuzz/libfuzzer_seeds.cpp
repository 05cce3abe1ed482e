// libFuzzer builds (scripts/fuzz.sh): with ANS_FUZZ_SEEDS_DIR set, the target's built-in seeds (ans_fuzz_seeds)
// are written there before libFuzzer reads its corpus folders, so generated inputs (CDR messages, a .glb) start
// the corpus without being committed.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

extern "C" __attribute__((weak)) void ans_fuzz_seeds(void (*emit)(const std::uint8_t* data, std::size_t size));

namespace {
std::filesystem::path g_dir;
int g_count = 0;
void write_seed(const std::uint8_t* data, std::size_t size) {
  std::ofstream out(g_dir / ("seed-" + std::to_string(g_count++)), std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* dir = std::getenv("ANS_FUZZ_SEEDS_DIR");
  if (dir == nullptr || ans_fuzz_seeds == nullptr) return 0;
  g_dir = dir;
  std::filesystem::create_directories(g_dir);
  ans_fuzz_seeds(&write_seed);
  return 0;
}
