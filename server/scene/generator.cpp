#include "server/scene/generator.h"

#include <cmath>
#include <map>

#include "common/error.h"
#include "common/log.h"
#include "server/scene/mesh_builder.h"
#include "server/scene/random.h"
#include "server/scene/textures.h"

namespace ans::scene {

SizeClass parse_size_class(std::string_view name) {
  if (name == "small") return SizeClass::Small;
  if (name == "large") return SizeClass::Large;
  if (name == "xl") return SizeClass::XL;
  throw Error("unknown size class '" + std::string(name) + "' (expected small, large or xl)");
}

const char* to_string(SizeClass size) {
  switch (size) {
    case SizeClass::Small: return "small";
    case SizeClass::Large: return "large";
    case SizeClass::XL: return "xl";
  }
  return "?";
}

AreaRange area_range(SizeClass size) {
  switch (size) {
    case SizeClass::Small: return {16.0, 36.0};
    case SizeClass::Large: return {55.0, 100.0};
    case SizeClass::XL: return {100.0, 300.0};
  }
  return {16.0, 36.0};
}

Split parse_split(std::string_view name) {
  if (name == "train") return Split::Train;
  if (name == "val") return Split::Val;
  if (name == "test") return Split::Test;
  throw Error("unknown split '" + std::string(name) + "' (expected train, val or test)");
}

const char* to_string(Split split) {
  switch (split) {
    case Split::Train: return "train";
    case Split::Val: return "val";
    case Split::Test: return "test";
  }
  return "?";
}

uint64_t split_scene_seed(Split split, uint64_t seed, uint32_t index) {
  const uint64_t body = mix64(mix64(seed) + index) >> 2;
  return (static_cast<uint64_t>(split) << 62) | body;
}

void GeneratorConfig::validate() const {
  require(std::isfinite(detail) && detail > 0.0 && detail <= 100.0,
          "GeneratorConfig: detail must be in (0, 100], got " + std::to_string(detail));
  require(target_triangles >= 1000, "GeneratorConfig: target_triangles must be at least 1000");
  require(office_probability >= 0.0 && office_probability <= 1.0,
          "GeneratorConfig: office_probability must be in [0, 1]");
  require(furniture_density >= 0.0 && furniture_density <= 3.0, "GeneratorConfig: furniture_density must be in [0, 3]");
  require(std::isfinite(shell_edge_scale) && shell_edge_scale >= 1.0 && shell_edge_scale <= 100.0,
          "GeneratorConfig: shell_edge_scale must be in [1, 100], got " + std::to_string(shell_edge_scale));
}

namespace {

struct Look {
  Eigen::Vector3f color;
  TexturePattern pattern;
  bool textured;
  double uv_scale_m;
};

Eigen::Vector3f jitter(const Eigen::Vector3f& c, Rng& rng, float amount = 0.08f) {
  Eigen::Vector3f out = c;
  for (int k = 0; k < 3; ++k)
    out[k] = std::clamp(out[k] + static_cast<float>(uniform(rng, -amount, amount)), 0.02f, 1.0f);
  return out;
}

// Owns the scene's palette: one colour (and texture) per material name, chosen once per scene.
class Palette {
 public:
  Palette(MeshBuilder& b, Rng& rng, bool textures) : b_(b), rng_(rng), textures_(textures) {}

  int get(const std::string& name) {
    auto it = cache_.find(name);
    if (it != cache_.end()) return it->second;
    const Look look = look_for(name);
    const Eigen::Vector3f color = jitter(look.color, rng_);
    int tex = -1;
    if (textures_ && look.textured) {
      Texture t = make_texture(look.pattern, color, rng_);
      t.name = name + "_" + t.name;
      tex = b_.add_texture(std::move(t));
    }
    // Textured materials carry the colour in the texture; the base colour stays white so it is not applied twice.
    const int m = b_.material(name, tex >= 0 ? Eigen::Vector3f::Ones() : color, tex);
    cache_.emplace(name, m);
    uv_scale_.emplace(name, look.uv_scale_m);
    return m;
  }
  double uv_scale(const std::string& name) {
    get(name);
    return uv_scale_.at(name);
  }

 private:
  static Look look_for(const std::string& n) {
    using P = TexturePattern;
    if (n == "floor_wood") return {{0.55f, 0.38f, 0.22f}, P::Wood, true, 1.2};
    if (n == "floor_tile") return {{0.82f, 0.8f, 0.75f}, P::Tile, true, 1.2};
    if (n == "floor_carpet") return {{0.45f, 0.42f, 0.4f}, P::Carpet, true, 0.8};
    if (n == "floor_concrete") return {{0.6f, 0.6f, 0.58f}, P::Plaster, true, 2.0};
    if (n == "wall_brick") return {{0.62f, 0.3f, 0.22f}, P::Brick, true, 1.0};
    if (n == "wall_tile") return {{0.85f, 0.87f, 0.88f}, P::Tile, true, 0.8};
    if (n == "ceiling_plaster") return {{0.93f, 0.93f, 0.9f}, P::Plaster, true, 2.0};
    if (n == "rug_wool") return {{0.6f, 0.25f, 0.2f}, P::Rug, true, 1.0};
    if (n == "furniture_table" || n == "furniture_desk" || n == "furniture_shelf" || n == "furniture_bed" ||
        n == "furniture_wardrobe")
      return {{0.5f, 0.34f, 0.2f}, P::Wood, true, 0.8};
    if (n == "furniture_sofa" || n == "bed_mattress" || n == "furniture_chair")
      return {{0.35f, 0.4f, 0.55f}, P::Fabric, true, 0.5};
    if (n == "furniture_ceramic") return {{0.95f, 0.95f, 0.95f}, P::Plaster, false, 1.0};
    if (n == "furniture_tv") return {{0.05f, 0.05f, 0.06f}, P::Plaster, false, 1.0};
    if (n == "furniture_counter") return {{0.3f, 0.3f, 0.32f}, P::Plaster, true, 1.0};
    if (n == "column_concrete") return {{0.7f, 0.7f, 0.68f}, P::Plaster, true, 1.0};
    if (n.rfind("wall_paint", 0) == 0) return {{0.85f, 0.82f, 0.75f}, P::Plaster, false, 1.0};
    return {{0.6f, 0.55f, 0.5f}, P::Plaster, false, 1.0};  // cabinets and anything else
  }

  MeshBuilder& b_;
  Rng& rng_;
  bool textures_;
  std::map<std::string, int> cache_;
  std::map<std::string, double> uv_scale_;
};

std::string floor_material(RoomType t, Rng& rng) {
  switch (t) {
    case RoomType::Kitchen:
    case RoomType::Bathroom: return "floor_tile";
    case RoomType::Office:
    case RoomType::Meeting: return chance(rng, 0.8) ? "floor_carpet" : "floor_concrete";
    case RoomType::Storage: return "floor_concrete";
    case RoomType::Bedroom: return chance(rng, 0.6) ? "floor_carpet" : "floor_wood";
    default: return chance(rng, 0.7) ? "floor_wood" : "floor_tile";
  }
}

// Painted walls get a distinct colour per room: names wall_paint, wall_paint_2, ... would hide what they are, so
// all are "wall_paint" and differ in base colour only.
int wall_material(RoomType t, Rng& rng, MeshBuilder& b, Palette& pal) {
  if (t == RoomType::Bathroom) return pal.get("wall_tile");
  if (chance(rng, 0.12)) return pal.get("wall_brick");
  static const Eigen::Vector3f kPaints[] = {{0.9f, 0.88f, 0.8f}, {0.75f, 0.82f, 0.85f}, {0.85f, 0.78f, 0.7f},
                                            {0.7f, 0.8f, 0.7f},  {0.92f, 0.92f, 0.92f}, {0.8f, 0.7f, 0.75f}};
  return b.material("wall_paint", jitter(kPaints[uniform_int(rng, 0, 5)], rng, 0.04f));
}

void build_shell(const Layout& L, double ceiling, double door_h, double edge_scale, MeshBuilder& b, Palette& pal,
                 Rng& rng) {
  std::vector<int> wall_mat(L.rooms.size());
  for (const Room& r : L.rooms) {
    const std::string fm = floor_material(r.type, rng);
    const int fmat = pal.get(fm), cmat = pal.get("ceiling_plaster");
    wall_mat[static_cast<size_t>(r.id)] = wall_material(r.type, rng, b, pal);
    for (const auto& rc : r.rects) {
      const double x0 = rc.x0 * Layout::kCell, y0 = rc.y0 * Layout::kCell;
      const double dx = (rc.x1 - rc.x0) * Layout::kCell, dy = (rc.y1 - rc.y0) * Layout::kCell;
      b.add_quad({x0, y0, 0}, {dx, 0, 0}, {0, dy, 0}, fmat, pal.uv_scale(fm), edge_scale);
      b.add_quad({x0, y0, ceiling}, {0, dy, 0}, {dx, 0, 0}, cmat, pal.uv_scale("ceiling_plaster"), edge_scale);
    }
  }
  auto mat_of = [&](int room) { return room < 0 ? -1 : wall_mat[static_cast<size_t>(room)]; };
  for (const Wall& w : L.walls) {
    const double h = w.thickness_m / 2;
    const int neg = mat_of(w.room_neg), pos = mat_of(w.room_pos);
    const int jamb = neg >= 0 ? neg : pos;
    auto emit = [&](double a, double c, double z0, double z1, bool end_a, bool end_c, bool bottom) {
      Eigen::Vector3d lo, hi;
      std::array<int, 6> m{};
      if (w.along_x) {
        lo = {a, w.coord - h, z0};
        hi = {c, w.coord + h, z1};
        m = {end_a ? jamb : -1, end_c ? jamb : -1, neg, pos, bottom ? jamb : -1, -1};
      } else {
        lo = {w.coord - h, a, z0};
        hi = {w.coord + h, c, z1};
        m = {neg, pos, end_a ? jamb : -1, end_c ? jamb : -1, bottom ? jamb : -1, -1};
      }
      b.add_box(lo, hi, m, 1.0, edge_scale);
    };
    for (const auto& [a, c] : w.solid_pieces()) {
      const bool opening_a = a > w.s0 - h + 1e-9, opening_c = c < w.s1 + h - 1e-9;
      emit(a, c, 0.0, ceiling, opening_a, opening_c, false);
    }
    for (const auto& [o0, o1] : w.openings) emit(o0, o1, door_h, ceiling, false, false, true);
  }
}

}  // namespace

GeneratedScene generate_scene(const GeneratorConfig& config, uint64_t seed, const std::string& id) {
  config.validate();
  const AreaRange range = area_range(config.size);
  constexpr int kAttempts = 12;
  for (int attempt = 0;; ++attempt) {
    Rng rng = make_rng(seed, static_cast<uint64_t>(attempt));
    GeneratedScene s;
    s.id = id.empty() ? "procedural_" + std::to_string(seed) : id;
    s.size = config.size;
    s.seed = seed;
    s.office = chance(rng, config.office_probability);
    s.ceiling_m = uniform(rng, 2.6, 3.0);
    s.door_height_m = uniform(rng, 2.0, 2.1);

    // Furniture takes ~10-15% of the floor: aim the layout above the free-area target.
    const double free_target = uniform(rng, range.lo_m2 + 0.05 * (range.hi_m2 - range.lo_m2),
                                       range.hi_m2 - 0.05 * (range.hi_m2 - range.lo_m2));
    LayoutParams lp;
    lp.office = s.office;
    lp.target_area_m2 = free_target / (config.furniture_density > 0 ? 0.88 : 1.0);
    switch (config.size) {
      case SizeClass::Small: lp.rooms = uniform_int(rng, 1, 3); break;
      case SizeClass::Large: lp.rooms = uniform_int(rng, 3, 7); break;
      case SizeClass::XL:
        lp.rooms = std::clamp(static_cast<int>(lp.target_area_m2 / uniform(rng, 16, 24)), 6, 12);
        break;
    }
    s.layout = make_layout(lp, rng);

    std::vector<uint8_t> occ = s.layout.wall_mask();
    for (uint8_t& o : occ) o = o ? kWall : kFree;
    // Keep a zone in front of and behind every door free of furniture (rugs excepted).
    for (const Door& d : s.layout.doors) {
      const double along = d.width_m / 2 + 0.1, across = 1.0;
      const Eigen::Vector2d half = d.wall_along_x ? Eigen::Vector2d(along, across) : Eigen::Vector2d(across, along);
      const Eigen::Vector2d lo = d.center - half, hi = d.center + half;
      for (int j = std::max(0, static_cast<int>(lo.y() / Layout::kCell));
           j < std::min(s.layout.ny, static_cast<int>(hi.y() / Layout::kCell) + 1); ++j)
        for (int i = std::max(0, static_cast<int>(lo.x() / Layout::kCell));
             i < std::min(s.layout.nx, static_cast<int>(hi.x() / Layout::kCell) + 1); ++i)
          if (occ[static_cast<size_t>(j) * s.layout.nx + i] == kFree)
            occ[static_cast<size_t>(j) * s.layout.nx + i] = kReserved;
    }

    MeshBuilder builder;
    Palette palette(builder, rng, config.textures);
    build_shell(s.layout, s.ceiling_m, s.door_height_m, config.shell_edge_scale, builder, palette, rng);
    FurnishParams fp;
    fp.ceiling_m = s.ceiling_m;
    fp.density = config.furniture_density;
    fp.material = [&](const std::string& name) { return palette.get(name); };
    s.furniture = furnish(s.layout, fp, occ, builder, rng);

    size_t floor_cells = 0, free_cells = 0;
    for (size_t k = 0; k < occ.size(); ++k) {
      if (s.layout.labels[k] < 0 || occ[k] == kWall) continue;
      ++floor_cells;
      if (occ[k] != kObstacle) ++free_cells;
    }
    const double cell_area = Layout::kCell * Layout::kCell;
    s.floor_area_m2 = floor_cells * cell_area;
    s.free_area_m2 = free_cells * cell_area;
    const bool in_range = s.free_area_m2 >= range.lo_m2 && s.free_area_m2 <= range.hi_m2;
    if (!in_range && attempt + 1 < kAttempts) continue;
    if (!in_range)
      log::warn("scene", s.id, ": free area ", s.free_area_m2, " m2 outside the ", to_string(config.size),
                " range after ", kAttempts, " attempts");

    const auto budget = static_cast<size_t>(static_cast<double>(config.target_triangles) * config.detail);
    s.tessellation_edge_m = builder.edge_for_target(budget);
    s.mesh = builder.build(s.tessellation_edge_m, "procedural:" + s.id);
    return s;
  }
}

}  // namespace ans::scene
