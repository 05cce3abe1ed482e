#pragma once
// Small convex-polygon helpers for rasterising mesh triangles into top-down grids (internal to server/nav).
// A triangle is clipped to a height band in 3D, then its xy projection (a convex polygon, possibly degenerate:
// a vertical wall projects to a segment) is walked row by row.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace ans::nav::detail {

// A convex polygon with at most 9 vertices (a triangle clipped by 2 planes has at most 5; by 4 more lines, 9).
struct Poly {
  Eigen::Vector3d v[12];
  int n = 0;
};

// Sutherland-Hodgman against one half-space: keeps points with sign * (p[axis] - value) >= 0.
inline Poly clip(const Poly& in, int axis, double value, double sign) {
  Poly out;
  for (int i = 0; i < in.n; ++i) {
    const Eigen::Vector3d& a = in.v[i];
    const Eigen::Vector3d& b = in.v[(i + 1) % in.n];
    const double da = sign * (a[axis] - value), db = sign * (b[axis] - value);
    if (da >= 0) out.v[out.n++] = a;
    if ((da >= 0) != (db >= 0)) {
      const double t = da / (da - db);
      Eigen::Vector3d p = a + t * (b - a);
      p[axis] = value;  // exact on the clip plane
      out.v[out.n++] = p;
    }
  }
  return out;
}

// The triangle's part with z in [zmin, zmax].
inline Poly clip_triangle_z(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                            double zmin, double zmax) {
  Poly p;
  p.v[0] = a.cast<double>();
  p.v[1] = b.cast<double>();
  p.v[2] = c.cast<double>();
  p.n = 3;
  p = clip(p, 2, zmin, +1.0);
  if (p.n == 0) return p;
  return clip(p, 2, zmax, -1.0);
}

// The x extent of the polygon's part with y in [y0, y1]; false if empty.
inline bool x_extent_in_strip(const Poly& p, double y0, double y1, double& xmin, double& xmax) {
  Poly q = clip(p, 1, y0, +1.0);
  if (q.n == 0) return false;
  q = clip(q, 1, y1, -1.0);
  if (q.n == 0) return false;
  xmin = q.v[0].x();
  xmax = xmin;
  for (int i = 1; i < q.n; ++i) {
    xmin = std::min(xmin, q.v[i].x());
    xmax = std::max(xmax, q.v[i].x());
  }
  return true;
}

inline double dist_point_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance in xy from p to the projected convex polygon (0 inside). Works for degenerate polygons.
inline double dist_point_poly_xy(const Eigen::Vector2d& p, const Poly& poly) {
  if (poly.n == 1) return (poly.v[0].head<2>() - p).norm();
  bool inside = poly.n >= 3;
  double area_sign = 0.0;
  double best = 1e300;
  for (int i = 0; i < poly.n; ++i) {
    const Eigen::Vector2d a = poly.v[i].head<2>(), b = poly.v[(i + 1) % poly.n].head<2>();
    best = std::min(best, dist_point_segment(p, a, b));
    const double cross = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
    if (cross != 0.0) {
      if (area_sign == 0.0) area_sign = cross;
      else if ((cross > 0) != (area_sign > 0)) inside = false;
    }
  }
  return inside && area_sign != 0.0 ? 0.0 : best;
}

}  // namespace ans::nav::detail
