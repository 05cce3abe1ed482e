#include "agent/mapping/mapper.h"

#include <algorithm>

#include "common/error.h"
#include "server/nav/patch_placement.h"

namespace ans::mapping {

void MapperConfig::validate() const {
  require(map_size > 0 && map_size % 2 == 0, "mapper: map_size must be a positive even number");
  projection.validate();
  require(projection.vision_range <= map_size, "mapper: vision_range larger than the map");
  scan_match.validate();
}

Mapper::Mapper(const MapperConfig& config) : config_(config), projector_((config.validate(), config.projection)) {}

nav::GridSpec Mapper::map_spec() const {
  nav::GridSpec s;
  s.cell_m = config_.projection.cell_m;
  s.width = s.height = config_.map_size;
  s.origin = Eigen::Vector2d::Constant(-0.5 * config_.map_size * s.cell_m);
  return s;
}

void Mapper::reset(MapState& state) const {
  const nav::GridSpec s = map_spec();
  for (nav::Grid<float>* g : {&state.obstacle, &state.explored}) {
    if (g->data.size() != static_cast<size_t>(s.size())) {
      *g = nav::Grid<float>(s, 0.0f);
    } else {
      g->spec = s;
      std::fill(g->data.begin(), g->data.end(), 0.0f);
    }
  }
  state.ego.assign(2 * static_cast<size_t>(config_.projection.patch_cells()), 0.0f);
  state.scan_points.reserve(2 * static_cast<size_t>(config_.scan_match.max_points + 1));
}

void Mapper::project(MapState& state, std::span<const float> depth) const {
  require(state.ego.size() == 2 * static_cast<size_t>(config_.projection.patch_cells()), "mapper: update before reset");
  projector_.project(depth, state.ego);
}

void Mapper::update(MapState& state, std::span<const float> depth, const Pose2& T_map_agent) const {
  require(state.ego.size() == 2 * static_cast<size_t>(config_.projection.patch_cells()), "mapper: update before reset");
  projector_.project(depth, state.ego);
  aggregate(state, state.ego, T_map_agent);
}

void Mapper::aggregate(MapState& state, std::span<const float> ego_patch, const Pose2& T_map_agent) const {
  const int V = config_.projection.vision_range;
  const size_t n = static_cast<size_t>(V) * V;
  require(ego_patch.size() == 2 * n, "mapper: egocentric patch must have 2 x V x V values");
  require(state.obstacle.data.size() == static_cast<size_t>(map_spec().size()), "mapper: aggregate before reset");
  const float* obs = ego_patch.data();
  const float* exp = ego_patch.data() + n;
  float* mo = state.obstacle.data.data();
  float* me = state.explored.data.data();
  const double cell = config_.projection.cell_m;
  if (config_.bilinear) {
    nav::for_each_cell_under_patch(map_spec(), T_map_agent, V, cell, [&](int64_t k, double u, double v) {
      mo[k] = std::max(mo[k], nav::sample_patch_bilinear(obs, V, u, v));
      me[k] = std::max(me[k], nav::sample_patch_bilinear(exp, V, u, v));
    });
  } else {
    nav::for_each_cell_under_patch(map_spec(), T_map_agent, V, cell, [&](int64_t k, double u, double v) {
      mo[k] = std::max(mo[k], nav::sample_patch_nearest(obs, V, u, v));
      me[k] = std::max(me[k], nav::sample_patch_nearest(exp, V, u, v));
    });
  }
}

}  // namespace ans::mapping
