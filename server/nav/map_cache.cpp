#include "server/nav/map_cache.h"

#include <cstdlib>
#include <functional>

#include <cstring>
#include <cstdio>

#include "common/error.h"
#include "common/files.h"
#include "common/log.h"

namespace ans::nav {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'A', 'N', 'S', 'N', 'A', 'V', '0', '1'};

struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <typename T> void value(const T& v) { bytes(&v, sizeof(T)); }
};

struct Writer {
  std::string out;
  template <typename T> void value(const T& v) { out.append(reinterpret_cast<const char*>(&v), sizeof(T)); }
  void bytes(const std::vector<uint8_t>& v) { out.append(reinterpret_cast<const char*>(v.data()), v.size()); }
};

struct Reader {
  const std::string& in;
  size_t pos = 0;
  const fs::path& path;
  void need(size_t n) {
    if (pos + n > in.size()) throw Error(path.string() + ": truncated scene-maps cache");
  }
  template <typename T> T value() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, in.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  void bytes(std::vector<uint8_t>& v) {
    need(v.size());
    std::memcpy(v.data(), in.data() + pos, v.size());
    pos += v.size();
  }
};

}  // namespace

uint64_t mesh_hash(const scene::Mesh& mesh) {
  Fnv f;
  f.bytes(mesh.positions.data(), mesh.positions.size() * sizeof(Eigen::Vector3f));
  f.bytes(mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
  return f.h;
}

uint64_t scene_maps_key(uint64_t hash, const NavOptions& o, double floor_z) {
  Fnv f;
  f.value(hash);
  for (double v : {o.cell_m, o.obstacle_min_m, o.obstacle_max_m, o.robot_radius_m, o.floor_tolerance_m, o.padding_m,
                   o.floor.max_slope_deg, o.floor.bin_m, o.floor.min_area_m2}) {
    f.value(v);
  }
  f.value(o.floor.two_sided);
  f.value(floor_z);
  return f.h;
}

fs::path scene_maps_cache_path(const fs::path& scene_file, uint64_t key) {
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(key));
  return fs::path(scene_file.string() + ".navmaps-" + hex + ".bin.gz");
}

void write_scene_maps(const fs::path& path, const SceneMaps& m, uint64_t key) {
  Writer w;
  w.out.append(kMagic, sizeof(kMagic));
  w.value(key);
  w.value(m.floor_z);
  w.value(m.spec.cell_m);
  w.value(m.spec.origin.x());
  w.value(m.spec.origin.y());
  w.value(static_cast<int32_t>(m.spec.width));
  w.value(static_cast<int32_t>(m.spec.height));
  w.bytes(m.obstacle.data);
  w.bytes(m.floor.data);
  w.bytes(m.navigable.data);
  // Write then rename, so a concurrent reader never sees half a file.
  const fs::path tmp = path.string() + ".tmp";
  write_text_file(tmp, gzip(w.out));
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);  // no half-written leftovers beside the scene
    throw Error("cannot write " + path.string() + ": " + why);
  }
}

std::optional<SceneMaps> read_scene_maps(const fs::path& path, uint64_t key) {
  if (!fs::exists(path)) return std::nullopt;
  const std::string data = gunzip(read_text_file(path), path.string());
  Reader r{data, 0, path};
  r.need(sizeof(kMagic));
  if (std::memcmp(data.data(), kMagic, sizeof(kMagic)) != 0) throw Error(path.string() + ": not a scene-maps cache");
  r.pos = sizeof(kMagic);
  if (r.value<uint64_t>() != key) return std::nullopt;
  SceneMaps m;
  m.floor_z = r.value<double>();
  m.spec.cell_m = r.value<double>();
  const double ox = r.value<double>(), oy = r.value<double>();
  m.spec.origin = {ox, oy};
  m.spec.width = r.value<int32_t>();
  m.spec.height = r.value<int32_t>();
  if (m.spec.width <= 0 || m.spec.height <= 0 || m.spec.size() > (int64_t{1} << 28) || !(m.spec.cell_m > 0)) {
    throw Error(path.string() + ": corrupt scene-maps cache (bad grid size)");
  }
  m.obstacle = Grid<uint8_t>(m.spec);
  m.floor = Grid<uint8_t>(m.spec);
  m.navigable = Grid<uint8_t>(m.spec);
  r.bytes(m.obstacle.data);
  r.bytes(m.floor.data);
  r.bytes(m.navigable.data);
  if (r.pos != data.size()) throw Error(path.string() + ": corrupt scene-maps cache (trailing bytes)");
  label_components(m);
  return m;
}

fs::path fallback_cache_path(const fs::path& cache_file) {
  fs::path root;
  if (const char* d = std::getenv("ANS_CACHE_DIR"); d != nullptr && *d != '\0') {
    root = d;
  } else if (const char* x = std::getenv("XDG_CACHE_HOME"); x != nullptr && *x != '\0') {
    root = fs::path(x) / "ans";
  } else if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0') {
    root = fs::path(h) / ".cache" / "ans";
  } else {
    root = fs::temp_directory_path() / "ans-cache";
  }
  std::error_code ec;
  const std::string where = fs::weakly_canonical(cache_file, ec).string();
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx",
                static_cast<unsigned long long>(std::hash<std::string>{}(ec ? cache_file.string() : where)));
  return root / "navmaps" / (std::string(hex) + "-" + cache_file.filename().string());
}

SceneMaps load_or_build_scene_maps(const scene::Mesh& mesh, const NavOptions& options, const FloorQuery& floor,
                                   const fs::path& cache_file) {
  options.validate();
  const double floor_z = find_floor_height(mesh, floor, options.floor);
  const uint64_t key = scene_maps_key(mesh_hash(mesh), options, floor_z);
  const fs::path fallback = fallback_cache_path(cache_file);
  for (const fs::path& file : {cache_file, fallback}) {
    try {
      if (auto m = read_scene_maps(file, key)) {
        m->scene = mesh.source;
        m->options = options;
        return std::move(*m);
      }
    } catch (const Error& e) {
      log::warn("nav", e.what(), "; rebuilding it");
    }
  }
  SceneMaps m = build_scene_maps_at(mesh, floor_z, options);
  try {
    write_scene_maps(cache_file, m, key);
    return m;
  } catch (const std::exception& e) {
    // A folder the user cannot write to (a shared dataset): the cache goes to the user's cache folder.
    try {
      fs::create_directories(fallback.parent_path());
      write_scene_maps(fallback, m, key);
      log::info("nav", "cannot write the scene-maps cache next to the scene (", cache_file.string(), ": ", e.what(),
                "); cached in ", fallback.string());
    } catch (const std::exception& e2) {
      log::warn("nav", "cannot write the scene-maps cache ", cache_file.string(), " (", e.what(), ") nor ",
                fallback.string(), " (", e2.what(), "); the maps are rebuilt each time");
    }
  }
  return m;
}

}  // namespace ans::nav
