#include "server/sim/dataset_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "server/nav/fast_marching.h"

namespace ans::sim {

namespace {

std::string metres(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f m", v);
  return b;
}

}  // namespace

DatasetCheck check_habitat_dataset(DatasetConfig config, double geodesic_tolerance,
                                   const SceneModelOptions& options) {
  require(geodesic_tolerance > 0.0, "dataset check: the geodesic tolerance must be > 0");
  config.strict = false;
  config.goals = false;
  config.max_episodes = 0;
  DatasetCheck out;
  Dataset d;
  try {
    d = load_habitat_dataset(config, options);
  } catch (const Error& e) {
    // Nothing can run: the skipped lines were logged; the message says how many.
    out.problems.emplace_back(e.what());
    return out;
  }
  out.problems = d.skipped;
  out.runnable = d.episodes.size();
  out.episodes = d.episodes.size() + d.skipped.size();
  nav::FastMarching fmm;
  for (std::size_t i = 0; i < d.episodes.size(); ++i) {
    const scene::PointNavEpisode& p = d.pointnav[i];
    const EpisodeSpec& e = d.episodes[i];
    const std::string what = "episode " + p.episode_id + " of " + p.scene_id + ": ";
    if (p.goals.empty()) continue;  // exploration episodes need none
    const Eigen::Vector3d goal = scene::habitat_to_world(p.goals.front().position);
    if (std::abs(goal.z() - e.scene->floor_z()) > 0.5) {
      out.problems.push_back(what + "its goal (z " + metres(goal.z()) + ") is on another floor than its start (z " +
                             metres(e.scene->floor_z()) + "); ans plans on one floor");
      continue;
    }
    const nav::SceneMaps& maps = e.scene->maps();
    const Eigen::Vector2d start(e.T_world_start.x, e.T_world_start.y), target(goal.x(), goal.y());
    const double ours = nav::geodesic_distance(fmm, maps.spec, maps.navigable.data, start, target);
    if (!std::isfinite(ours)) {
      out.problems.push_back(what + "its goal (" + metres(goal.x()) + ", " + metres(goal.y()) +
                             ") cannot be reached from its start (another region, or off the navigable area)");
      continue;
    }
    if (!p.geodesic_distance || *p.geodesic_distance <= 0.0) continue;
    ++out.geodesic_checked;
    const double gap = std::abs(ours - *p.geodesic_distance) / *p.geodesic_distance;
    out.worst_geodesic_gap = std::max(out.worst_geodesic_gap, gap);
    if (gap > geodesic_tolerance) {
      char b[160];
      std::snprintf(b, sizeof b, "geodesic distance %.2f m in the file, %.2f m here (%+.0f%%, tolerance %.0f%%)",
                    *p.geodesic_distance, ours, 100.0 * (ours - *p.geodesic_distance) / *p.geodesic_distance,
                    100.0 * geodesic_tolerance);
      out.problems.push_back(what + b);
    }
  }
  return out;
}

}  // namespace ans::sim
