#include "server/nav/floor.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "common/error.h"
#include "common/geometry.h"

namespace ans::nav {

void FloorOptions::validate() const {
  require(max_slope_deg >= 0.0 && max_slope_deg < 90.0, "floor: max_slope_deg must be in [0, 90)");
  require(bin_m > 0.0, "floor: bin_m must be > 0");
  require(min_area_m2 >= 0.0, "floor: min_area_m2 must be >= 0");
}

namespace {

struct Upward {
  Eigen::Vector3d a, b, c;
  double area;
};

std::vector<Upward> upward_triangles(const scene::Mesh& mesh, const FloorOptions& o) {
  const double cos_max = std::cos(deg2rad(o.max_slope_deg));
  std::vector<Upward> out;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3d a = mesh.positions[mesh.indices[3 * t]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len <= 0.0) continue;
    if ((o.two_sided ? std::abs(n.z()) : n.z()) / len < cos_max) continue;
    out.push_back({a, b, c, 0.5 * len});
  }
  return out;
}

// Height of the triangle's plane over xy if xy is inside its projection.
std::optional<double> height_under(const Upward& t, const Eigen::Vector2d& p) {
  const Eigen::Vector2d a = t.a.head<2>(), b = t.b.head<2>(), c = t.c.head<2>();
  const double d = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  if (d == 0.0) return std::nullopt;
  const double u = ((p - a).x() * (c - a).y() - (p - a).y() * (c - a).x()) / d;
  const double v = ((b - a).x() * (p - a).y() - (b - a).y() * (p - a).x()) / d;
  const double eps = 1e-9;
  if (u < -eps || v < -eps || u + v > 1.0 + eps) return std::nullopt;
  return t.a.z() + u * (t.b.z() - t.a.z()) + v * (t.c.z() - t.a.z());
}

}  // namespace

bool is_walkable_face(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                      const FloorOptions& o) {
  const Eigen::Vector3f n = (b - a).cross(c - a);
  const float len = n.norm();
  if (!(len > 0.0f)) return false;
  return (o.two_sided ? std::abs(n.z()) : n.z()) / len >= std::cos(deg2rad(o.max_slope_deg));
}

std::vector<FloorCandidate> floor_candidates(const scene::Mesh& mesh, const FloorOptions& options) {
  options.validate();
  std::map<long, std::pair<double, double>> bins;  // bin -> (area, area * z)
  for (const Upward& t : upward_triangles(mesh, options)) {
    const double z = (t.a.z() + t.b.z() + t.c.z()) / 3.0;
    auto& bin = bins[std::lround(std::floor(z / options.bin_m))];
    bin.first += t.area;
    bin.second += t.area * z;
  }
  // Merge runs of adjacent non-empty bins (a slightly uneven floor spreads over two bins).
  std::vector<FloorCandidate> out;
  long prev = 0;
  bool open = false;
  double area = 0.0, moment = 0.0;
  auto flush = [&] {
    if (open && area >= options.min_area_m2) out.push_back({moment / area, area});
    area = moment = 0.0;
  };
  for (const auto& [bin, am] : bins) {
    if (!open || bin > prev + 1) {
      flush();
      open = true;
    }
    area += am.first;
    moment += am.second;
    prev = bin;
  }
  flush();
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.area_m2 > b.area_m2; });
  return out;
}

double find_floor_height(const scene::Mesh& mesh, const FloorQuery& query, const FloorOptions& options) {
  const auto candidates = floor_candidates(mesh, options);
  if (candidates.empty()) {
    throw Error("scene " + mesh.source + ": no floor found (no upward-facing surface of at least " +
                std::to_string(options.min_area_m2) + " m2)");
  }
  if (!query.start_xy) return candidates.front().z;

  // Heights of walkable surfaces right under the start, matched to the candidates.
  const double tol = 2.0 * options.bin_m;
  std::vector<double> under;
  for (const Upward& t : upward_triangles(mesh, options)) {
    if (auto h = height_under(t, *query.start_xy)) under.push_back(*h);
  }
  std::optional<double> best;
  for (const FloorCandidate& c : candidates) {
    const bool has_surface = std::any_of(under.begin(), under.end(), [&](double h) { return std::abs(h - c.z) <= tol; });
    if (!has_surface) continue;
    if (query.start_z) {
      if (c.z > *query.start_z + 0.5) continue;
      if (!best || c.z > *best) best = c.z;
    } else if (!best || c.z < *best) {
      best = c.z;
    }
  }
  if (!best) {
    std::ostringstream os;
    os << "scene " << mesh.source << ": no floor under the start position (" << query.start_xy->x() << ", "
       << query.start_xy->y() << ")";
    throw Error(os.str());
  }
  return *best;
}

}  // namespace ans::nav
