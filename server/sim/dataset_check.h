#pragma once
// `ans scenes check`: what of a habitat-layout dataset (habitat_dataset.h) cannot run here as the file says, one
// line per episode: a missing or unreadable scene, a start off the navigable area (or in mid-air), a goal on another
// floor or in another region (unreachable), and a geodesic distance that disagrees with ours by more than the
// tolerance (a navmesh and ans's 5 cm grid differ a little; a large gap means the scene or the axes are not what the
// episode assumes).
#include <cstddef>
#include <string>
#include <vector>

#include "server/sim/habitat_dataset.h"

namespace ans::sim {

struct DatasetCheck {
  std::size_t episodes = 0;                // episodes of the file that passed the filter
  std::size_t runnable = 0;                // start on a navigable floor (ans explore / server run these)
  std::vector<std::string> problems;       // one line each: "episode ID of SCENE: ..."
  std::size_t geodesic_checked = 0;        // episodes with a goal and a geodesic distance in the file
  double worst_geodesic_gap = 0.0;         // largest |ours - file| / file among those
};

// Loads the scenes as load_habitat_dataset does (never strict). geodesic_tolerance: relative, e.g. 0.10.
DatasetCheck check_habitat_dataset(DatasetConfig config, double geodesic_tolerance,
                                   const SceneModelOptions& options = {});

}  // namespace ans::sim
