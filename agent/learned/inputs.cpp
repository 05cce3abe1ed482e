#include "agent/learned/inputs.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "common/error.h"

namespace ans::learned {

void GlobalInputSpec::validate() const {
  require(G >= 1 && L >= G && M >= L, "global input: need 1 <= G <= L <= M");
  if (M % G != 0)
    throw Error("global input: the map side (" + std::to_string(M) + " cells, --map-size) must be a multiple of the "
                "global policy's G = " + std::to_string(G));
  if (L % G != 0)
    throw Error("global input: the local window (" + std::to_string(L) + " cells) must be a multiple of G = " +
                std::to_string(G));
}

GlobalInputSpec GlobalInputSpec::for_map(int M, int G) {
  GlobalInputSpec s;
  s.M = M;
  s.L = G * std::max(1, (M / 2) / std::max(1, G));  // about half the map, a multiple of G
  s.G = G;
  s.validate();
  return s;
}

namespace {

inline std::uint8_t quantise(float p) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(p, 0.0f, 1.0f) * 255.0f));
}

// Max-pools the side x side block at (x0, y0) of an M-wide grid into G x G (block side / G), quantised.
template <typename T, typename Q>
void pool(const T* grid, int M, int x0, int y0, int side, int G, Q q, std::uint8_t* out) {
  const int k = side / G;
  for (int gy = 0; gy < G; ++gy) {
    std::uint8_t* row = out + static_cast<size_t>(gy) * G;
    std::fill(row, row + G, std::uint8_t{0});
    for (int dy = 0; dy < k; ++dy) {
      const T* src = grid + static_cast<size_t>(y0 + gy * k + dy) * M + x0;
      for (int gx = 0; gx < G; ++gx) {
        T m = src[gx * k];
        for (int dx = 1; dx < k; ++dx) m = std::max(m, src[gx * k + dx]);
        row[gx] = std::max(row[gx], q(m));
      }
    }
  }
}

}  // namespace

Eigen::Vector2i build_global_input(const GlobalInputSpec& s, const mapping::MapState& map,
                                   const nav::Grid<std::uint8_t>& visited, const Eigen::Vector2i& agent,
                                   std::span<std::uint8_t> out) {
  const size_t GG = static_cast<size_t>(s.G) * s.G;
  if (out.size() != 8 * GG || map.obstacle.width() != s.M || map.obstacle.height() != s.M ||
      visited.width() != s.M || visited.height() != s.M)
    throw Error("global input: buffers do not match the " + std::to_string(s.M) + "-cell map / G = " +
                std::to_string(s.G));
  const Eigen::Vector2i corner(std::clamp(agent.x() - s.L / 2, 0, s.M - s.L),
                               std::clamp(agent.y() - s.L / 2, 0, s.M - s.L));
  const auto qf = [](float v) { return quantise(v); };
  const auto qb = [](std::uint8_t v) { return v ? std::uint8_t{255} : std::uint8_t{0}; };
  std::uint8_t* o = out.data();
  pool(map.obstacle.data.data(), s.M, corner.x(), corner.y(), s.L, s.G, qf, o);
  pool(map.explored.data.data(), s.M, corner.x(), corner.y(), s.L, s.G, qf, o + GG);
  pool(visited.data.data(), s.M, corner.x(), corner.y(), s.L, s.G, qb, o + 3 * GG);
  pool(map.obstacle.data.data(), s.M, 0, 0, s.M, s.G, qf, o + 4 * GG);
  pool(map.explored.data.data(), s.M, 0, 0, s.M, s.G, qf, o + 5 * GG);
  pool(visited.data.data(), s.M, 0, 0, s.M, s.G, qb, o + 7 * GG);
  // Current position: a 3 x 3 block of full-resolution cells (as the reference), pooled.
  std::memset(o + 2 * GG, 0, GG);
  std::memset(o + 6 * GG, 0, GG);
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = agent.x() + dx, y = agent.y() + dy;
      if (x < 0 || y < 0 || x >= s.M || y >= s.M) continue;
      o[6 * GG + static_cast<size_t>(y / (s.M / s.G)) * s.G + x / (s.M / s.G)] = 255;
      const int lx = x - corner.x(), ly = y - corner.y();
      if (lx < 0 || ly < 0 || lx >= s.L || ly >= s.L) continue;
      o[2 * GG + static_cast<size_t>(ly / (s.L / s.G)) * s.G + lx / (s.L / s.G)] = 255;
    }
  }
  return corner;
}

Eigen::Vector2d goal_from_action(const GlobalInputSpec& s, const nav::GridSpec& map, const Eigen::Vector2i& corner,
                                 float action_x, float action_y) {
  auto cell = [&](float a) {
    const double p = 1.0 / (1.0 + std::exp(-static_cast<double>(a)));
    return std::clamp(static_cast<int>(std::floor(p * s.G)), 0, s.G - 1);
  };
  const double k = static_cast<double>(s.L) / s.G;
  const double cx = corner.x() + (cell(action_x) + 0.5) * k, cy = corner.y() + (cell(action_y) + 0.5) * k;
  return map.origin + Eigen::Vector2d(cx, cy) * map.cell_m;
}

void downscale_rgb(std::span<const std::uint8_t> in, int S_in, std::span<std::uint8_t> out, int S_out) {
  if (S_out <= 0 || S_in % S_out != 0 || in.size() != static_cast<size_t>(S_in) * S_in * 3 ||
      out.size() != static_cast<size_t>(S_out) * S_out * 3)
    throw Error("frames: cannot downscale a " + std::to_string(S_in) + "-pixel frame to " + std::to_string(S_out));
  if (S_in == S_out) {
    std::memcpy(out.data(), in.data(), in.size());
    return;
  }
  const int k = S_in / S_out;
  const int area = k * k;
  for (int r = 0; r < S_out; ++r) {
    for (int c = 0; c < S_out; ++c) {
      int sum[3] = {0, 0, 0};
      for (int dr = 0; dr < k; ++dr) {
        const std::uint8_t* p = in.data() + (static_cast<size_t>(r * k + dr) * S_in + c * k) * 3;
        for (int dc = 0; dc < k; ++dc)
          for (int ch = 0; ch < 3; ++ch) sum[ch] += p[dc * 3 + ch];
      }
      std::uint8_t* q = out.data() + (static_cast<size_t>(r) * S_out + c) * 3;
      for (int ch = 0; ch < 3; ++ch) q[ch] = static_cast<std::uint8_t>((sum[ch] + area / 2) / area);
    }
  }
}

Pose2 corrected_pose_change(const Pose2& odometry, float dx_m, float dy_m, float dtheta_rad) {
  return {odometry.x + dx_m, odometry.y + dy_m, wrap_angle(odometry.theta + dtheta_rad)};
}

}  // namespace ans::learned
