#include "common/geometry.h"

#include <gtest/gtest.h>

namespace ans {

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(deg2rad(350)), deg2rad(-10), 1e-12);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 1e-15);
}

TEST(Pose2, ComposeThenBetweenRoundTrips) {
  const Pose2 T_world_a{1.0, 2.0, deg2rad(30)};
  const Pose2 T_a_b{0.25, -0.1, deg2rad(-10)};
  const Pose2 T_world_b = T_world_a * T_a_b;
  const Pose2 back = T_world_a.between(T_world_b);
  EXPECT_NEAR(back.x, T_a_b.x, 1e-12);
  EXPECT_NEAR(back.y, T_a_b.y, 1e-12);
  EXPECT_NEAR(back.theta, T_a_b.theta, 1e-12);
}

TEST(Pose2, ForwardStepMovesAlongHeading) {
  const Pose2 T_world_a{0.0, 0.0, kPi / 2};
  const Pose2 moved = T_world_a * Pose2{0.25, 0.0, 0.0};
  EXPECT_NEAR(moved.x, 0.0, 1e-12);
  EXPECT_NEAR(moved.y, 0.25, 1e-12);
}

TEST(Pose2, InverseComposesToIdentity) {
  const Pose2 p{-3.0, 0.5, deg2rad(170)};
  const Pose2 id = p * p.inverse();
  EXPECT_NEAR(id.x, 0.0, 1e-12);
  EXPECT_NEAR(id.y, 0.0, 1e-12);
  EXPECT_NEAR(id.theta, 0.0, 1e-12);
}

}  // namespace ans
