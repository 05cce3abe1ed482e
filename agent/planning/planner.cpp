#include "agent/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "common/error.h"

namespace ans::planning {

void PlannerConfig::validate() const {
  require(obstacle_threshold >= 0.0f && obstacle_threshold < 1.0f, "planner: obstacle_threshold must be in [0, 1)");
  require(dilation_radius_m >= 0.0, "planner: dilation_radius_m must be >= 0");
  require(step_m > 0.0, "planner: step_m must be > 0");
  require(goal_radius_m >= 0.0, "planner: goal_radius_m must be >= 0");
  require(agent_clearance_m >= 0.0, "planner: agent_clearance_m must be >= 0");
  require(collision_threshold_m >= 0.0, "planner: collision_threshold_m must be >= 0");
  require(collision_length_cells > 0 && collision_buffer_cells >= 0 && collision_width_max >= 1,
          "planner: collision block sizes must be positive");
  require(stuck_steps > 0, "planner: stuck_steps must be > 0");
  require(turn_threshold_deg > 0.0 && turn_threshold_deg < 180.0, "planner: turn_threshold_deg must be in (0, 180)");
  require(guide_weight >= 0.0f && guide_weight <= 1.0f, "planner: guide_weight must be in [0, 1]");
}

namespace {

std::vector<Eigen::Vector2i> disk_offsets(double radius_cells) {
  std::vector<Eigen::Vector2i> out;
  const int k = static_cast<int>(std::floor(radius_cells));
  for (int dy = -k; dy <= k; ++dy)
    for (int dx = -k; dx <= k; ++dx)
      if (dx * dx + dy * dy <= radius_cells * radius_cells + 1e-9) out.push_back({dx, dy});
  return out;
}

}  // namespace

Planner::Planner(const PlannerConfig& config) : config_(config) { config_.validate(); }

void Planner::reset(PlannerState& s, const nav::GridSpec& map) const {
  for (nav::Grid<uint8_t>* grid : {&s.collision, &s.visited}) {
    if (grid->data.size() != static_cast<size_t>(map.size())) {
      *grid = nav::Grid<uint8_t>(map, 0);
    } else {
      grid->spec = map;
      std::fill(grid->data.begin(), grid->data.end(), uint8_t{0});
    }
  }
  for (std::vector<int64_t>* cells : {&s.collision_cells, &s.visited_cells}) {
    cells->clear();
    cells->reserve(4096);  // a 1000-step episode marks a few hundred of each
  }
  s.traversable.resize(static_cast<size_t>(map.size()));
  s.field_mask.resize(static_cast<size_t>(map.size()));
  s.field_goal = -1;
  s.fields_repaired = s.fields_marched = 0;
  s.flooded.resize(static_cast<size_t>(map.size()));
  s.flood_queue.reserve(static_cast<size_t>(map.size()));
  s.collision_width = 1;
  s.consecutive_collisions = 0;
  s.dilation = disk_offsets(config_.dilation_radius_m / map.cell_m);
  s.half_dilation = disk_offsets(0.5 * config_.dilation_radius_m / map.cell_m);
  s.clearance = disk_offsets(config_.agent_clearance_m / map.cell_m);
}

bool Planner::observe_motion(PlannerState& s, const Pose2& before, const Pose2& after, bool forward) const {
  const double dx = after.x - before.x, dy = after.y - before.y;
  {
    // The path between the two estimates, sampled at half a cell.
    const nav::GridSpec& g = s.visited.spec;
    const int n = 1 + static_cast<int>(std::ceil(std::hypot(dx, dy) / (0.5 * g.cell_m)));
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const Eigen::Vector2i c = g.cell_of(before.x + t * dx, before.y + t * dy);
      if (g.contains(c.x(), c.y()) && !s.visited.at(c.x(), c.y())) {
        s.visited.at(c.x(), c.y()) = 1;
        s.visited_cells.push_back(g.index(c.x(), c.y()));
      }
    }
  }
  if (!forward) return false;
  if (std::abs(dx) < 0.05 && std::abs(dy) < 0.05) {
    s.collision_width = std::min(s.collision_width + 2, config_.collision_width_max);
  } else {
    s.collision_width = 1;
  }
  if (std::hypot(dx, dy) >= config_.collision_threshold_m) {
    s.consecutive_collisions = 0;
    return false;
  }
  ++s.consecutive_collisions;
  const nav::GridSpec& g = s.collision.spec;
  const double c = std::cos(before.theta), sn = std::sin(before.theta);
  const int w = s.collision_width;
  for (int i = 0; i < config_.collision_length_cells; ++i) {
    for (int j = 0; j < w; ++j) {
      // +0.5: aim at cell centres, so float rounding at cell borders cannot skip a cell.
      const double ahead = (i + config_.collision_buffer_cells + 0.5) * g.cell_m, right = (j - w / 2) * g.cell_m;
      const Eigen::Vector2i cell = g.cell_of(before.x + ahead * c + right * sn, before.y + ahead * sn - right * c);
      if (g.contains(cell.x(), cell.y()) && !s.collision.at(cell.x(), cell.y())) {
        s.collision.at(cell.x(), cell.y()) = 1;
        s.collision_cells.push_back(g.index(cell.x(), cell.y()));
      }
    }
  }
  return true;
}

void Planner::build_traversable(PlannerState& s, std::span<const float> obstacle, const Pose2& T_map_agent,
                                bool full) const {
  s.flood_current = false;  // the grid changes
  const nav::GridSpec& g = s.collision.spec;
  const int w = g.width, h = g.height;
  std::fill(s.traversable.begin(), s.traversable.end(), uint8_t{1});
  const auto block_around = [&](int ix, int iy, const std::vector<Eigen::Vector2i>& disk) {
    for (const auto& d : disk) {
      const int x = ix + d.x(), y = iy + d.y();
      if (x >= 0 && y >= 0 && x < w && y < h) s.traversable[static_cast<size_t>(y) * w + x] = 0;
    }
  };
  // Obstacles lie only where the robot has looked: blocks of cells with none are skipped by a compare the compiler
  // vectorises, so the scan costs what was seen, not the grid.
  const float t = config_.obstacle_threshold;
  const std::vector<Eigen::Vector2i>& disk = full ? s.dilation : s.half_dilation;
  const size_t n = obstacle.size();
  constexpr size_t kBlock = 32;
  for (size_t b = 0; b < n; b += kBlock) {
    const size_t end = std::min(n, b + kBlock);
    bool any = false;
    for (size_t k = b; k < end; ++k) any |= obstacle[k] > t;
    if (!any) continue;
    for (size_t k = b; k < end; ++k)
      if (obstacle[k] > t) block_around(static_cast<int>(k % w), static_cast<int>(k / w), disk);
  }
  const Eigen::Vector2i a = g.cell_of(T_map_agent.x, T_map_agent.y);
  for (const auto& d : s.clearance) {
    const int x = a.x() + d.x(), y = a.y() + d.y();
    if (g.contains(x, y)) s.traversable[static_cast<size_t>(g.index(x, y))] = 1;
  }
  // Where the agent has been is free whatever the map says since: the way back out of a tight spot.
  for (const int64_t k : s.visited_cells) s.traversable[static_cast<size_t>(k)] = 1;
  // Collision cells after the clearance: the clearance forgives mapping noise under the agent, but a bump is
  // certain. Cleared, the cells just ahead of a blocked agent kept a short-term goal 0.1 m into the obstacle and
  // the agent pressed on for hundreds of steps. Only its own 3 x 3 block stays free (as the reference keeps it).
  for (const int64_t k : s.collision_cells)
    block_around(static_cast<int>(k % w), static_cast<int>(k / w), s.dilation);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (g.contains(a.x() + dx, a.y() + dy))
        s.traversable[static_cast<size_t>(g.index(a.x() + dx, a.y() + dy))] = 1;
}

void Planner::flood_from(PlannerState& s, int64_t start) const {
  if (s.flood_current) return;  // this plan's march already flooded this grid from the agent
  s.flood_current = true;
  const int w = s.collision.spec.width, h = s.collision.spec.height;
  std::fill(s.flooded.begin(), s.flooded.end(), uint8_t{0});
  s.flood_queue.clear();
  if (!s.traversable[static_cast<size_t>(start)]) return;
  s.flooded[static_cast<size_t>(start)] = 1;
  s.flood_queue.push_back(static_cast<int32_t>(start));
  for (size_t head = 0; head < s.flood_queue.size(); ++head) {
    const int32_t c = s.flood_queue[head];
    const int x = c % w, y = c / w;
    const int32_t nb[4] = {x > 0 ? c - 1 : -1, x + 1 < w ? c + 1 : -1, y > 0 ? c - w : -1, y + 1 < h ? c + w : -1};
    for (const int32_t n : nb) {
      if (n < 0 || s.flooded[static_cast<size_t>(n)] || !s.traversable[static_cast<size_t>(n)]) continue;
      s.flooded[static_cast<size_t>(n)] = 1;
      s.flood_queue.push_back(n);
    }
  }
}

int Planner::window_cells(double cell_m) const { return static_cast<int>(std::ceil(config_.step_m / cell_m)) + 1; }

void Planner::march_to_agent(PlannerState& s, int gx, int gy, int64_t agent_index) const {
  s.to_goal.start(s.collision.spec, s.traversable);
  s.to_goal.add_source_cell(gx, gy);
  finish_march(s, s.collision.spec.index(gx, gy), agent_index);
}

void Planner::finish_march(PlannerState& s, int64_t goal_cell, int64_t agent_index) const {
  if (config_.guide_weight > 0.0f) {
    // Every cell of the plan's window below the agent's distance has a key below the agent's + this.
    const float margin = config_.guide_weight * static_cast<float>((window_cells(s.collision.spec.cell_m) + 1) *
                                                                   s.collision.spec.cell_m);
    // A goal cut off from the agent would have the march flood the goal's whole side of the map; past a budget a
    // flood fill from the agent (~50x cheaper per cell) tells whether the goal can be reached at all.
    constexpr int64_t kBudgetCells = 8192;
    if (s.to_goal.run_toward(agent_index, margin, config_.guide_weight, kBudgetCells)) return;
    flood_from(s, agent_index);
    if (!s.flooded[static_cast<size_t>(goal_cell)]) {
      s.to_goal.start(s.collision.spec, s.traversable);  // no field: the agent's distance stays +inf
      return;
    }
    s.to_goal.run_toward(agent_index, margin, config_.guide_weight);
  } else {
    s.to_goal.run(agent_index);
  }
}

bool Planner::repair_field(PlannerState& s, int64_t goal_cell, int64_t agent_index) const {
  if (!config_.repair_field || s.field_goal != goal_cell) return false;
  const int w = s.collision.spec.width, h = s.collision.spec.height;
  const std::vector<float>& d = s.to_goal.distances();
  const auto fixed = [&](int64_t k) { return s.to_goal.is_final(k); };
  float level = nav::FastMarching::kInf;
  const std::size_t n = s.traversable.size();
  const uint8_t* now = s.traversable.data();
  const uint8_t* then = s.field_mask.data();
  constexpr std::size_t kBlock = 64;  // equal blocks are skipped with one memcmp: most of the grid is unchanged
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t e = std::min(n, b + kBlock);
    if (std::memcmp(now + b, then + b, e - b) == 0) continue;
    for (std::size_t k = b; k < e; ++k) {
      if (now[k] == then[k]) continue;
      const auto idx = static_cast<int64_t>(k);
      if (!now[k]) {  // newly blocked: what lay above it may have come through it
        if (fixed(idx)) level = std::min(level, d[k]);
        continue;
      }
      // Newly free: it may open a shorter way to what lies above its fixed neighbours.
      const int ix = static_cast<int>(idx % w), iy = static_cast<int>(idx / w);
      for (const int64_t m : {ix > 0 ? idx - 1 : -1, ix + 1 < w ? idx + 1 : -1, iy > 0 ? idx - w : -1,
                              iy + 1 < h ? idx + w : -1})
        if (m >= 0 && fixed(m)) level = std::min(level, d[static_cast<size_t>(m)]);
    }
  }
  s.to_goal.restart_above(level);
  finish_march(s, goal_cell, agent_index);
  return true;
}

PlanResult Planner::plan(PlannerState& s, std::span<const float> obstacle, const Pose2& T_map_agent,
                         const Eigen::Vector2d& goal) const {
  const nav::GridSpec& g = s.collision.spec;
  require(g.size() > 0, "planner: plan before reset");
  require(obstacle.size() == static_cast<size_t>(g.size()), "planner: obstacle map size differs from the reset grid");
  const Eigen::Vector2d agent(T_map_agent.x, T_map_agent.y);
  const Eigen::Vector2i a = g.cell_of(agent.x(), agent.y());
  if (!g.contains(a.x(), a.y())) {
    std::ostringstream os;
    os << "planner: agent position (" << agent.x() << ", " << agent.y() << ") is outside the map";
    throw Error(os.str());
  }
  build_traversable(s, obstacle, T_map_agent, /*full=*/true);
  const int64_t agent_index = g.index(a.x(), a.y());

  PlanResult r;
  Eigen::Vector2i gc = g.cell_of(goal.x(), goal.y());
  gc = gc.cwiseMax(0).cwiseMin(Eigen::Vector2i(g.width - 1, g.height - 1));
  r.goal_used = g.contains(g.cell_of(goal.x(), goal.y()).x(), g.cell_of(goal.x(), goal.y()).y()) ? goal
                                                                                                   : g.center_of(gc.x(), gc.y());
  const int64_t goal_index = g.index(gc.x(), gc.y());
  if (repair_field(s, goal_index, agent_index)) {
    ++s.fields_repaired;
  } else {
    march_to_agent(s, gc.x(), gc.y(), agent_index);
    ++s.fields_marched;
  }
  // Only a field of the plain traversable grid that reached the agent is kept for the next plan.
  s.field_goal = -1;
  if (config_.repair_field && s.to_goal.at(a.x(), a.y()) < nav::FastMarching::kInf) {
    std::copy(s.traversable.begin(), s.traversable.end(), s.field_mask.begin());
    s.field_goal = goal_index;
  }
  if (!(s.to_goal.at(a.x(), a.y()) < nav::FastMarching::kInf) && s.half_dilation.size() < s.dilation.size()) {
    build_traversable(s, obstacle, T_map_agent, /*full=*/false);
    march_to_agent(s, gc.x(), gc.y(), agent_index);
  }
  if (!(s.to_goal.at(a.x(), a.y()) < nav::FastMarching::kInf)) {
    // Unreachable (or on an obstacle): aim at the reachable cell nearest to it (ties: the one nearest the agent).
    // Reachability is a flood fill, ~50x cheaper per cell than a march; only the path to the chosen cell is marched.
    r.goal_reachable = false;
    flood_from(s, agent_index);  // a no-op when the last march flooded this grid already
    double best = 1e300, best_agent = 1e300;
    Eigen::Vector2i best_cell = a;
    for (const int32_t k : s.flood_queue) {
      const Eigen::Vector2i c(k % g.width, k / g.width);
      const double e = (c - gc).cast<double>().squaredNorm();
      const double to_agent = (c - a).cast<double>().squaredNorm();
      if (e < best || (e == best && to_agent < best_agent)) best = e, best_agent = to_agent, best_cell = c;
    }
    gc = best_cell;
    r.goal_used = g.center_of(gc.x(), gc.y());
    march_to_agent(s, gc.x(), gc.y(), agent_index);
  }
  r.goal_distance_m = s.to_goal.at(a.x(), a.y());
  const double straight = (r.goal_used - agent).norm();
  r.goal_reached = straight <= config_.goal_radius_m;
  if (straight <= config_.step_m) {
    r.short_term_goal = r.goal_used;
  } else {
    // The cell nearest to the goal (by FMM distance) within step_m of the agent.
    const int k = window_cells(g.cell_m);
    float best = s.to_goal.at(a.x(), a.y());
    r.short_term_goal = agent;
    for (int dy = -k; dy <= k; ++dy) {
      for (int dx = -k; dx <= k; ++dx) {
        const int x = a.x() + dx, y = a.y() + dy;
        const float v = s.to_goal.at(x, y);
        if (v < best && (g.center_of(x, y) - agent).norm() <= config_.step_m) {
          best = v;
          r.short_term_goal = g.center_of(x, y);
        }
      }
    }
  }
  const Eigen::Vector2d to = r.short_term_goal - agent;
  r.distance_m = to.norm();
  r.angle_deg = r.distance_m > 0 ? rad2deg(wrap_angle(std::atan2(to.y(), to.x()) - T_map_agent.theta)) : 0.0;
  r.stuck = s.consecutive_collisions >= config_.stuck_steps;
  return r;
}

LocalAction deterministic_action(const PlanResult& plan, const PlannerConfig& config) {
  if (plan.goal_reached) return LocalAction::Stop;
  if (plan.angle_deg > config.turn_threshold_deg) return LocalAction::TurnLeft;
  if (plan.angle_deg < -config.turn_threshold_deg) return LocalAction::TurnRight;
  return LocalAction::Forward;
}

}  // namespace ans::planning
