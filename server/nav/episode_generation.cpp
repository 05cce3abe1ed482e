#include "server/nav/episode_generation.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/geometry.h"
#include "common/log.h"
#include "server/nav/fast_marching.h"

namespace ans::nav {

Difficulty parse_difficulty(const std::string& name) {
  if (name == "any") return Difficulty::Any;
  if (name == "easy") return Difficulty::Easy;
  if (name == "medium") return Difficulty::Medium;
  if (name == "hard") return Difficulty::Hard;
  if (name == "hard-gedr") return Difficulty::HardGedr;
  if (name == "hard-dist") return Difficulty::HardDist;
  throw Error("unknown difficulty '" + name + "' (expected any|easy|medium|hard|hard-gedr|hard-dist)");
}

const char* to_string(Difficulty d) {
  switch (d) {
    case Difficulty::Easy: return "easy";
    case Difficulty::Medium: return "medium";
    case Difficulty::Hard: return "hard";
    case Difficulty::HardGedr: return "hard-gedr";
    case Difficulty::HardDist: return "hard-dist";
    default: return "any";
  }
}

void EpisodeGenConfig::validate() const {
  require(episodes >= 0, "episode generation: episodes must be >= 0");
  require(min_any_m >= 0.0 && max_any_m > min_any_m, "episode generation: need 0 <= min_any_m < max_any_m");
  require(min_ratio >= 1.0, "episode generation: min_ratio must be >= 1");
  require(straight_keep_prob >= 0.0 && straight_keep_prob <= 1.0,
          "episode generation: straight_keep_prob must be in [0, 1]");
  require(goal_radius_m > 0.0, "episode generation: goal_radius_m must be > 0");
  require(goal_tries > 0 && start_tries > 0, "episode generation: tries must be > 0");
}

void EpisodeGenConfig::range(double& lo, double& hi) const {
  switch (difficulty) {
    case Difficulty::Easy: lo = 1.5, hi = 3.0; break;
    case Difficulty::Medium: lo = 3.0, hi = 5.0; break;
    case Difficulty::Hard: lo = 5.0, hi = 30.0; break;
    case Difficulty::HardDist: lo = 10.0 + 1e-9, hi = 60.0; break;
    default: lo = min_any_m, hi = max_any_m;
  }
}

namespace {
const char* difficulty_of(double d) { return d < 3.0 ? "easy" : d < 5.0 ? "medium" : "hard"; }

int largest_component(const SceneMaps& maps) {
  if (maps.component_cells.empty()) return -1;
  return static_cast<int>(std::max_element(maps.component_cells.begin(), maps.component_cells.end()) -
                          maps.component_cells.begin());
}
}  // namespace

double largest_component_area_m2(const SceneMaps& maps) {
  const int c = largest_component(maps);
  return c < 0 ? 0.0 : static_cast<double>(maps.component_cells[static_cast<size_t>(c)]) * maps.spec.cell_area_m2();
}

std::vector<scene::PointNavEpisode> generate_pointnav_episodes(const SceneMaps& maps, const std::string& scene_id,
                                                               const EpisodeGenConfig& config, Rng& rng) {
  config.validate();
  const int comp = largest_component(maps);
  require(comp >= 0, "scene " + maps.scene + ": no navigable area to place episodes on");
  std::vector<int64_t> cells;
  for (int64_t k = 0; k < maps.spec.size(); ++k) {
    if (maps.component.data[static_cast<size_t>(k)] == comp) cells.push_back(k);
  }
  double lo, hi;
  config.range(lo, hi);
  std::uniform_int_distribution<size_t> pick(0, cells.size() - 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int w = maps.spec.width;
  auto centre = [&](int64_t k) { return maps.spec.center_of(static_cast<int>(k % w), static_cast<int>(k / w)); };

  FastMarching fm;
  std::vector<scene::PointNavEpisode> out;
  for (int e = 0; e < config.episodes; ++e) {
    bool done = false;
    for (int s = 0; s < config.start_tries && !done; ++s) {
      const Eigen::Vector2d start = centre(cells[pick(rng)]);
      fm.start(maps.spec, maps.navigable.data);
      fm.add_source_point(start);
      fm.run();
      for (int g = 0; g < config.goal_tries; ++g) {
        const Eigen::Vector2d goal = centre(cells[pick(rng)]);
        const double euclid = (goal - start).norm();
        const double geo = std::max(fm.at_point(goal), euclid);  // as geodesic_distance()
        if (!(geo >= lo && geo <= hi) || euclid <= 0.0) continue;
        if (geo / euclid < config.required_ratio()) continue;
        if (geo / euclid < config.min_ratio && u01(rng) > config.straight_keep_prob) continue;
        scene::PointNavEpisode ep;
        ep.episode_id = std::to_string(out.size());
        ep.scene_id = scene_id;
        ep.start_position = scene::world_to_habitat({start.x(), start.y(), maps.floor_z});
        ep.start_rotation = scene::heading_to_habitat_rotation(u01(rng) * 2.0 * kPi - kPi);
        scene::NavGoal goal_entry;
        goal_entry.position = scene::world_to_habitat({goal.x(), goal.y(), maps.floor_z});
        goal_entry.radius = config.goal_radius_m;
        ep.goals.push_back(goal_entry);
        ep.geodesic_distance = geo;
        ep.info = {{"geodesic_distance", geo}, {"euclidean_distance", euclid}, {"difficulty", config.difficulty == Difficulty::HardGedr || config.difficulty == Difficulty::HardDist
                                     ? to_string(config.difficulty) : difficulty_of(geo)}};
        out.push_back(std::move(ep));
        done = true;
        break;
      }
    }
    if (!done) {
      log::warn("nav", "scene ", maps.scene, ": only ", out.size(), " of ", config.episodes, " episodes fit ",
                to_string(config.difficulty), " [", lo, ", ", hi, "] m");
      break;
    }
  }
  return out;
}

}  // namespace ans::nav
