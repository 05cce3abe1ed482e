// A standalone main for the libFuzzer targets in builds without libFuzzer (gcc, the normal build): runs every file
// of the given corpus folders, then mutates them (bit flips, byte writes, inserts, erases, truncation, splices)
// --runs times or for --seconds, deterministically from --seed. The input being run is written to crash-<target>.bin when the
// process dies of a signal or one input runs past --timeout (a hang), so a ctest failure can be replayed:
// `<target> crash-<target>.bin`.
// Real coverage-guided fuzzing: scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
// Optional per target: valid inputs (e.g. serialized messages) to start from; --write-seeds DIR stores them.
extern "C" __attribute__((weak)) void ans_fuzz_seeds(void (*emit)(const std::uint8_t* data, std::size_t size));

namespace {

const std::vector<std::uint8_t>* g_current = nullptr;
char g_crash_path[512] = "crash.bin";

void on_signal(int sig) {
  if (sig == SIGALRM) {
    const char msg[] = "fuzz: one input ran past --timeout (a hang)\n";
    ssize_t unused = ::write(2, msg, sizeof msg - 1);
    (void)unused;
    sig = SIGABRT;
  }
  if (g_current != nullptr) {
    const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ssize_t unused = ::write(fd, g_current->data(), g_current->size());
      (void)unused;
      ::close(fd);
    }
    const char msg[] = "fuzz: crashed; the input is in the crash file\n";
    ssize_t unused = ::write(2, msg, sizeof msg - 1);
    (void)unused;
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::vector<std::vector<std::uint8_t>>* g_seeds = nullptr;
void collect(const std::uint8_t* data, std::size_t size) { g_seeds->emplace_back(data, data + size); }

std::vector<std::uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void mutate(std::vector<std::uint8_t>& x, const std::vector<std::vector<std::uint8_t>>& corpus, std::mt19937_64& rng) {
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const std::size_t n = x.size();
    switch (rng() % 7) {
      case 0:
        if (n) x[rng() % n] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        if (n) x[rng() % n] = static_cast<std::uint8_t>(rng());
        break;
      case 2: {  // interesting values
        static const std::uint8_t v[] = {0, 1, 0x7f, 0x80, 0xff, '"', '{', '}', ',', '\n', '-', '9'};
        if (n) x[rng() % n] = v[rng() % sizeof v];
        break;
      }
      case 3:
        x.insert(x.begin() + static_cast<std::ptrdiff_t>(n ? rng() % (n + 1) : 0), 1 + rng() % 8,
                 static_cast<std::uint8_t>(rng()));
        break;
      case 4:
        if (n) {
          const std::size_t at = rng() % n, len = 1 + rng() % std::min<std::size_t>(n - at, 16);
          x.erase(x.begin() + static_cast<std::ptrdiff_t>(at), x.begin() + static_cast<std::ptrdiff_t>(at + len));
        }
        break;
      case 5:
        if (n) x.resize(rng() % n);
        break;
      case 6: {  // splice a piece of another input
        const auto& o = corpus[rng() % corpus.size()];
        if (o.empty()) break;
        const std::size_t from = rng() % o.size(), len = 1 + rng() % std::min<std::size_t>(o.size() - from, 64);
        x.insert(x.begin() + static_cast<std::ptrdiff_t>(n ? rng() % (n + 1) : 0), o.begin() + static_cast<std::ptrdiff_t>(from),
                 o.begin() + static_cast<std::ptrdiff_t>(from + len));
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 0.0;
  std::uint64_t runs = 0;  // mutated inputs to run (0: until --seconds); ctest uses runs: the same inputs anywhere
  unsigned timeout_s = 20;  // per input: longer is a hang, reported like a crash
  std::uint64_t seed = 1;
  std::string write_seeds;
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) seconds = std::stod(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::stoull(argv[++i]);
    else if (a == "--timeout" && i + 1 < argc) timeout_s = static_cast<unsigned>(std::stoul(argv[++i]));
    else if (a == "--write-seeds" && i + 1 < argc) write_seeds = argv[++i];
    else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "usage: %s [--seconds S | --runs N] [--seed N] [--timeout S] [--write-seeds DIR] [CORPUS_DIR|FILE ...]\n", argv[0]);
      return 2;
    } else inputs.emplace_back(a);
  }
  const std::string target = std::filesystem::path(argv[0]).filename().string();
  std::snprintf(g_crash_path, sizeof g_crash_path, "crash-%s.bin", target.c_str());
  std::vector<std::vector<std::uint8_t>> corpus;
  if (ans_fuzz_seeds != nullptr) {
    g_seeds = &corpus;
    ans_fuzz_seeds(&collect);
  }
  if (!write_seeds.empty()) {
    std::filesystem::create_directories(write_seeds);
    for (std::size_t k = 0; k < corpus.size(); ++k) {
      std::ofstream out(std::filesystem::path(write_seeds) / ("seed-" + std::to_string(k)), std::ios::binary);
      out.write(reinterpret_cast<const char*>(corpus[k].data()), static_cast<std::streamsize>(corpus[k].size()));
    }
    std::printf("fuzz %s: %zu seeds written to %s\n", target.c_str(), corpus.size(), write_seeds.c_str());
    return 0;
  }
  for (const auto& p : inputs) {
    if (std::filesystem::is_directory(p)) {
      for (const auto& f : std::filesystem::recursive_directory_iterator(p))
        if (f.is_regular_file()) corpus.push_back(read_file(f.path()));
    } else if (std::filesystem::exists(p)) {
      corpus.push_back(read_file(p));
    } else {
      std::fprintf(stderr, "fuzz %s: no such corpus %s\n", target.c_str(), p.string().c_str());
      return 2;
    }
  }
  if (corpus.empty()) corpus.emplace_back();
  for (int sig : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL, SIGALRM}) std::signal(sig, on_signal);
  std::uint64_t execs = 0;
  for (const auto& x : corpus) {
    g_current = &x;
    ::alarm(timeout_s);
    LLVMFuzzerTestOneInput(x.data(), x.size());
    ++execs;
  }
  std::mt19937_64 rng(seed);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::uint8_t> x;
  for (std::uint64_t mutated = 0; runs > 0 ? mutated < runs : (seconds > 0 && std::chrono::steady_clock::now() < end);
       ++mutated) {
    x = corpus[rng() % corpus.size()];
    mutate(x, corpus, rng);
    g_current = &x;
    ::alarm(timeout_s);
    LLVMFuzzerTestOneInput(x.data(), x.size());
    ++execs;
  }
  ::alarm(0);
  g_current = nullptr;
  std::printf("fuzz %s: %llu execs (%zu corpus inputs, then %s, seed %llu), 0 crashes\n", target.c_str(),
              static_cast<unsigned long long>(execs), corpus.size(),
              runs > 0 ? (std::to_string(runs) + " mutations").c_str()
                       : ("mutations for " + std::to_string(static_cast<int>(seconds)) + " s").c_str(),
              static_cast<unsigned long long>(seed));
  return 0;
}
