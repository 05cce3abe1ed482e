#pragma once
// Discretisation of the local policy's inputs, as the reference: the relative angle to the short-term goal in 5 deg
// bins (72), the distance in metres in 24 bins (5 cm up to 0.25 m, 25 cm up to 3 m, 1 m up to 10 m, then one bin),
// and the time since the last global goal. Plain functions, no LibTorch.
namespace ans::networks {

constexpr int kAngleBins = 72;
constexpr int kDistanceBins = 24;

int angle_bin(double relative_angle_deg);   // any angle; wrapped to [0, 360) then / 5
int distance_bin(double distance_m);         // negative distances count as 0
int time_bin(int steps_since_goal, int bins);  // clamped to [0, bins - 1]

}  // namespace ans::networks
