#pragma once
// PointNav episode generation on a scene's explorable region, after habitat-lab's generator: start and goal are
// navigable cells of one component, the goal's geodesic distance (Fast Marching) is within the difficulty's range,
// and episodes whose geodesic / euclidean ratio is below min_ratio (nearly straight paths) are kept only with
// probability straight_keep_prob, so most episodes need a detour.
#include <string>
#include <vector>

#include "common/rng.h"
#include "server/nav/top_down.h"
#include "server/scene/episodes.h"

namespace ans::nav {

// Any/Easy/Medium/Hard: geodesic ranges. The ANS paper's harder PointGoal splits (its Table 3): HardGedr, a
// geodesic / euclidean distance ratio >= 2 (paths around walls), any distance; HardDist, a geodesic distance over
// 10 m.
enum class Difficulty { Any, Easy, Medium, Hard, HardGedr, HardDist };
// any|easy|medium|hard|hard-gedr|hard-dist; throws ans::Error otherwise
Difficulty parse_difficulty(const std::string& name);
const char* to_string(Difficulty d);

struct EpisodeGenConfig {
  int episodes = 100;
  Difficulty difficulty = Difficulty::Any;
  // Geodesic ranges in metres: easy [1.5, 3), medium [3, 5), hard [5, 30], hard-dist (10, 60]; any and hard-gedr
  // = [min_any_m, max_any_m].
  double min_any_m = 1.0, max_any_m = 30.0;
  double min_ratio = 1.1;
  double straight_keep_prob = 0.2;
  double goal_radius_m = 0.2;  // success radius written into the goals
  int goal_tries = 200;        // goal samples per start
  int start_tries = 200;       // starts per episode before giving up
  void validate() const;
  void range(double& lo, double& hi) const;
  double required_ratio() const { return difficulty == Difficulty::HardGedr ? 2.0 : 0.0; }  // no exceptions
};

// Episodes on the largest navigable component of `maps`. Positions are written in habitat's frame (y up), at the
// floor height; scene_id is copied into every episode; info gets geodesic_distance, euclidean_distance and
// difficulty. Fewer episodes than asked (with a warning) when the scene is too small for the range.
std::vector<scene::PointNavEpisode> generate_pointnav_episodes(const SceneMaps& maps, const std::string& scene_id,
                                                               const EpisodeGenConfig& config, Rng& rng);

// The explorable area of the largest component (m2): the scene's headline explorable area.
double largest_component_area_m2(const SceneMaps& maps);

}  // namespace ans::nav
