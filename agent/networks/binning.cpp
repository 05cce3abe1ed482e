#include "agent/networks/binning.h"

#include <algorithm>
#include <cmath>

namespace ans::networks {

int angle_bin(double relative_angle_deg) {
  double a = std::fmod(relative_angle_deg, 360.0);
  if (a < 0) a += 360.0;
  return std::min(kAngleBins - 1, static_cast<int>(a / 5.0));
}

int distance_bin(double d) {
  // Bin edges of the reference's discretize(): 5 bins of 5 cm, 11 of 25 cm, 7 of 1 m, one for the rest.
  if (!(d > 0)) return 0;
  if (d < 0.25) return std::min(4, static_cast<int>(d / 0.05));
  if (d < 3.0) return 5 + std::min(10, static_cast<int>((d - 0.25) / 0.25));
  if (d < 10.0) return 16 + std::min(6, static_cast<int>(d - 3.0));
  return kDistanceBins - 1;
}

int time_bin(int steps, int bins) { return std::clamp(steps, 0, std::max(0, bins - 1)); }

}  // namespace ans::networks
