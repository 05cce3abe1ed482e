#include "server/scene/textures.h"

#include <algorithm>
#include <cmath>

#include "server/scene/random.h"

namespace ans::scene {

namespace {

// Tileable value noise on a period-`period` lattice.
class Noise {
 public:
  Noise(Rng& rng, int period) : period_(period), values_(static_cast<size_t>(period) * period) {
    for (float& v : values_) v = static_cast<float>(uniform01(rng));
  }
  float at(double x, double y) const {  // x, y in lattice units
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    auto v = [&](int i, int j) {
      i = ((i % period_) + period_) % period_;
      j = ((j % period_) + period_) % period_;
      return values_[static_cast<size_t>(j) * period_ + i];
    };
    const float sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    return (v(x0, y0) * (1 - sx) + v(x0 + 1, y0) * sx) * (1 - sy) +
           (v(x0, y0 + 1) * (1 - sx) + v(x0 + 1, y0 + 1) * sx) * sy;
  }

 private:
  int period_;
  std::vector<float> values_;
};

uint8_t to_u8(float v) { return static_cast<uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); }

}  // namespace

Texture make_texture(TexturePattern pattern, const Eigen::Vector3f& tint, Rng& rng, int size) {
  Texture tex;
  tex.width = tex.height = size;
  tex.rgb.resize(static_cast<size_t>(size) * size * 3);
  const Noise coarse(rng, 4), fine(rng, 16);
  const Eigen::Vector3f alt = (tint * static_cast<float>(uniform(rng, 0.6, 0.85))).eval();
  const int planks = uniform_int(rng, 3, 5);
  std::vector<float> plank_shade(static_cast<size_t>(planks));
  for (float& s : plank_shade) s = static_cast<float>(uniform(rng, 0.85, 1.1));
  const char* names[] = {"wood", "tile", "carpet", "brick", "plaster", "fabric", "rug"};
  tex.name = std::string("procedural_") + names[static_cast<int>(pattern)];

  for (int r = 0; r < size; ++r) {
    for (int c = 0; c < size; ++c) {
      const double x = static_cast<double>(c) / size, y = static_cast<double>(r) / size;  // [0,1), tileable
      const float n1 = coarse.at(x * 4, y * 4), n2 = fine.at(x * 16, y * 16);
      Eigen::Vector3f col = tint;
      switch (pattern) {
        case TexturePattern::Wood: {  // planks along x, grain as stretched noise
          const int p = std::min(planks - 1, static_cast<int>(y * planks));
          const double in_plank = y * planks - p;
          const float grain = 0.85f + 0.25f * fine.at(x * 2, y * 16 + p * 3);
          col = tint * plank_shade[static_cast<size_t>(p)] * grain;
          if (in_plank < 0.04 || in_plank > 0.96) col *= 0.55f;
          break;
        }
        case TexturePattern::Tile: {  // 4x4 tiles with grout
          const double fx = x * 4 - std::floor(x * 4), fy = y * 4 - std::floor(y * 4);
          col = tint * (0.93f + 0.1f * n2);
          if (fx < 0.05 || fy < 0.05)
            col = Eigen::Vector3f::Constant(0.55f).cwiseProduct(tint + Eigen::Vector3f::Constant(0.3f));
          break;
        }
        case TexturePattern::Carpet: col = tint * (0.8f + 0.25f * n2 + 0.1f * n1); break;
        case TexturePattern::Brick: {  // 8 courses, running bond
          const int course = static_cast<int>(y * 8);
          const double bx = x * 4 + (course % 2) * 0.5;
          const double fx = bx - std::floor(bx), fy = y * 8 - course;
          col = (n1 > 0.5f ? tint : alt) * (0.85f + 0.2f * n2);
          if (fx < 0.06 || fy < 0.12) col = Eigen::Vector3f(0.75f, 0.73f, 0.68f);
          break;
        }
        case TexturePattern::Plaster: col = tint * (0.92f + 0.08f * n1 + 0.05f * n2); break;
        case TexturePattern::Fabric: {
          const bool weave = ((c / 2) + (r / 2)) % 2 == 0;
          col = tint * ((weave ? 0.95f : 0.85f) + 0.1f * n2);
          break;
        }
        case TexturePattern::Rug: {  // border and stripes
          const double b = std::min({x, y, 1 - x, 1 - y});
          col = b < 0.1 ? alt : (static_cast<int>(y * 10) % 2 ? tint : Eigen::Vector3f(tint * 0.8f + alt * 0.2f));
          col *= 0.85f + 0.2f * n2;
          break;
        }
      }
      uint8_t* px = tex.rgb.data() + (static_cast<size_t>(r) * size + c) * 3;
      px[0] = to_u8(col.x());
      px[1] = to_u8(col.y());
      px[2] = to_u8(col.z());
    }
  }
  return tex;
}

}  // namespace ans::scene
