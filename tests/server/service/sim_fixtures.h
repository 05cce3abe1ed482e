#pragma once
// Shared by the SimHost tests: a pool entry around a tiny box room (tests/server/sim/test_scenes.h).
#include <string>

#include "server/sim/scene_set.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::service::fixtures {

inline sim::SceneEntry room(const std::string& id, float w, float d) {
  sim::SceneEntry e;
  e.id = id;
  e.file = id + ".glb";
  e.size_class = "small";
  e.model = sim::SceneModel::build(sim::testing::box_room(w, d));
  return e;
}

}  // namespace ans::service::fixtures
