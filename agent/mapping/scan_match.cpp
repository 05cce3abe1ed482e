#include "agent/mapping/scan_match.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace ans::mapping {
namespace {

float bilinear(const nav::Grid<float>& g, double x, double y) {
  const double gx = (x - g.spec.origin.x()) / g.spec.cell_m - 0.5, gy = (y - g.spec.origin.y()) / g.spec.cell_m - 0.5;
  const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
  if (ix < 0 || iy < 0 || ix + 1 >= g.spec.width || iy + 1 >= g.spec.height) return 0.0f;
  const double a = gx - ix, b = gy - iy;
  const float* r0 = g.data.data() + static_cast<size_t>(iy) * g.spec.width + ix;
  const float* r1 = r0 + g.spec.width;
  return static_cast<float>((1 - b) * ((1 - a) * r0[0] + a * r0[1]) + b * ((1 - a) * r1[0] + a * r1[1]));
}

}  // namespace

void ScanMatchConfig::validate() const {
  require(max_shift_m >= 0 && shift_step_m > 0 && max_turn_deg >= 0 && turn_step_deg > 0,
          "scan match: window and steps must be non-negative / positive");
  require(prior_sigma_m > 0 && prior_sigma_deg > 0 && prior_weight >= 0, "scan match: bad prior");
  require(min_points >= 1 && max_points >= min_points, "scan match: need 1 <= min_points <= max_points");
  require(min_known_share >= 0 && min_known_share <= 1, "scan match: min_known_share must be in [0, 1]");
}

ScanMatchResult match_scan(const nav::Grid<float>& map_obstacle, const nav::Grid<float>& map_explored,
                           std::span<const float> ego_obstacle, int V, double c, const Pose2& T_pred,
                           const ScanMatchConfig& cfg, std::vector<float>& points) {
  ScanMatchResult r;
  r.T_map_agent = T_pred;
  // Obstacle cells as (forward, left) in metres (patch_placement.h: cell (i, j) centre at forward (V - i - 0.5) c,
  // left (V / 2 - j - 0.5) c).
  points.clear();
  int count = 0;
  for (int i = 0; i < V; ++i)
    for (int j = 0; j < V; ++j) count += ego_obstacle[static_cast<size_t>(i) * V + j] > 0.5f;
  if (count < cfg.min_points) return r;
  const int stride = (count + cfg.max_points - 1) / cfg.max_points;
  int seen = 0;
  for (int i = 0; i < V; ++i)
    for (int j = 0; j < V; ++j) {
      if (!(ego_obstacle[static_cast<size_t>(i) * V + j] > 0.5f) || seen++ % stride != 0) continue;
      points.push_back(static_cast<float>((V - i - 0.5) * c));
      points.push_back(static_cast<float>((0.5 * V - j - 0.5) * c));
    }
  const std::size_t n = points.size() / 2;
  // Only where the map already knows the place: new ground has nothing to match against.
  {
    const double cs = std::cos(T_pred.theta), sn = std::sin(T_pred.theta);
    std::size_t known = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double f = points[2 * k], l = points[2 * k + 1];
      known += bilinear(map_explored, T_pred.x + cs * f - sn * l, T_pred.y + sn * f + cs * l) > 0.5f;
    }
    if (static_cast<double>(known) < cfg.min_known_share * static_cast<double>(n)) return r;
  }
  const double sigma_t = cfg.prior_sigma_deg * kPi / 180.0;
  auto total_at = [&](double x0, double y0, double th, double* score_out) {
    const double cs = std::cos(th), sn = std::sin(th);
    double sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double f = points[2 * k], l = points[2 * k + 1];
      sum += bilinear(map_obstacle, x0 + cs * f - sn * l, y0 + sn * f + cs * l);
    }
    const double score = sum / static_cast<double>(n);
    const double dx = x0 - T_pred.x, dy = y0 - T_pred.y, dt = th - T_pred.theta;
    *score_out = score;
    return score - cfg.prior_weight * ((dx * dx + dy * dy) / (cfg.prior_sigma_m * cfg.prior_sigma_m) +
                                       dt * dt / (sigma_t * sigma_t));
  };
  // The window on the coarse grid, then two refinements of the best at half the steps each (coarse to fine).
  const int ns = static_cast<int>(std::floor(cfg.max_shift_m / cfg.shift_step_m + 1e-9));
  const int nt = static_cast<int>(std::floor(cfg.max_turn_deg / cfg.turn_step_deg + 1e-9));
  const double turn_step = cfg.turn_step_deg * kPi / 180.0;
  double best = total_at(T_pred.x, T_pred.y, T_pred.theta, &r.score_at_prediction);
  r.score = r.score_at_prediction;
  Pose2 at = T_pred;
  for (int level = 0; level < 3; ++level) {
    const double step = cfg.shift_step_m / (1 << level), tstep = turn_step / (1 << level);
    const int ws = level == 0 ? ns : 1, wt = level == 0 ? nt : 1;
    const Pose2 centre = at;
    for (int it = -wt; it <= wt; ++it)
      for (int ix = -ws; ix <= ws; ++ix)
        for (int iy = -ws; iy <= ws; ++iy) {
          if (it == 0 && ix == 0 && iy == 0) continue;  // scored already
          const Pose2 c{centre.x + ix * step, centre.y + iy * step, centre.theta + it * tstep};
          double score = 0;
          const double total = total_at(c.x, c.y, c.theta, &score);
          if (total > best) best = total, r.score = score, at = c;
        }
  }
  r.T_map_agent = at;
  r.matched = true;
  return r;
}

}  // namespace ans::mapping
