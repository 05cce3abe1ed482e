#include "server/scene/manifest.h"

#include <cmath>

#include "common/error.h"
#include "common/files.h"

namespace ans::scene {

namespace {
double round_to(double v, double step) { return std::round(v / step) * step; }
}  // namespace

nlohmann::json manifest_entry(const GeneratedScene& s, const std::string& file) {
  nlohmann::json rooms = nlohmann::json::array();
  for (const Room& r : s.layout.rooms) {
    nlohmann::json poly = nlohmann::json::array();
    for (const auto& p : r.polygon) poly.push_back({round_to(p.x(), 1e-3), round_to(p.y(), 1e-3)});
    rooms.push_back(
        {{"id", r.id}, {"type", to_string(r.type)}, {"area_m2", round_to(r.area_m2, 1e-3)}, {"polygon", poly}});
  }
  nlohmann::json doors = nlohmann::json::array();
  for (const Door& d : s.layout.doors)
    doors.push_back({{"center", {round_to(d.center.x(), 1e-3), round_to(d.center.y(), 1e-3)}},
                     {"width_m", round_to(d.width_m, 1e-3)},
                     {"rooms", {d.room_a, d.room_b}}});
  return {{"scene_id", s.id},
          {"file", file},
          {"size_class", to_string(s.size)},
          {"kind", s.office ? "office" : "home"},
          {"seed", s.seed},
          {"floor_area_m2", round_to(s.floor_area_m2, 1e-3)},
          {"free_area_m2", round_to(s.free_area_m2, 1e-3)},
          {"triangles", s.mesh.triangle_count()},
          {"ceiling_m", round_to(s.ceiling_m, 1e-3)},
          {"frame", "file y-up (glTF); world = (x, -z, y), z up, metres"},
          {"rooms", rooms},
          {"doors", doors}};
}

nlohmann::json to_json(const GeneratorConfig& c) {
  return {{"size_class", to_string(c.size)},          {"detail", c.detail},
          {"target_triangles", c.target_triangles},   {"office_probability", c.office_probability},
          {"furniture_density", c.furniture_density}, {"textures", c.textures}};
}

void write_manifest(const std::filesystem::path& path, const Manifest& m) {
  nlohmann::json j = {{"split", m.split}, {"seed", m.seed}, {"generator", m.generator}, {"scenes", m.scenes}};
  write_json_file(path, j, 1);
}

Manifest read_manifest(const std::filesystem::path& path) {
  const nlohmann::json j = read_json_file(path);
  require(j.is_object() && j.contains("scenes") && j["scenes"].is_array(),
          "manifest " + path.string() + ": expected an object with a \"scenes\" array");
  Manifest m;
  // Optional fields of the wrong type are a bad manifest (named), not a JSON library exception.
  require(!j.contains("split") || j["split"].is_string(), "manifest " + path.string() + ": \"split\" must be a string");
  require(!j.contains("seed") || j["seed"].is_number_unsigned(),
          "manifest " + path.string() + ": \"seed\" must be a non-negative integer");
  m.split = j.value("split", "");
  m.seed = j.value("seed", uint64_t{0});
  if (j.contains("generator")) m.generator = j["generator"];
  for (size_t i = 0; i < j["scenes"].size(); ++i) {
    const auto& s = j["scenes"][i];
    require(s.is_object() && s.contains("scene_id") && s["scene_id"].is_string() && s.contains("file") &&
                s["file"].is_string(),
            "manifest " + path.string() + ": scene " + std::to_string(i) + " needs string scene_id and file");
    m.scenes.push_back(s);
  }
  return m;
}

}  // namespace ans::scene
