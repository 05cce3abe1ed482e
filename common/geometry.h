#pragma once
// Planar poses on the floor (SE(2)) and angle helpers. World frame: x east, y north, z up, metres, radians,
// theta counter-clockwise from +x. Name poses by frames: T_world_agent maps agent coordinates into the world.
#include <cmath>
#include <numbers>

namespace ans {

constexpr double kPi = std::numbers::pi;
constexpr double deg2rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad2deg(double rad) { return rad * 180.0 / kPi; }

// Wraps to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

struct Pose2 {
  double x = 0.0, y = 0.0, theta = 0.0;

  // (this * other): other expressed in this pose's frame, mapped into the parent frame.
  Pose2 operator*(const Pose2& o) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, wrap_angle(theta + o.theta)};
  }
  Pose2 inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-(c * x + s * y), -(-s * x + c * y), wrap_angle(-theta)};
  }
  // The increment from this pose to `to`, in this pose's frame: to = this * between(to).
  Pose2 between(const Pose2& to) const { return inverse() * to; }
};

}  // namespace ans
