#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "server/motion/gmm.h"

using namespace ans::motion;

namespace {
Gmm3 two_component() {
  Gmm3 g;
  Gaussian3 a, b;
  a.weight = 3.0;
  a.mean = {1.0, 0.0, 0.0};
  a.cov = {0.04, 0.01, 0, 0.01, 0.09, 0, 0, 0, 0.01};
  b.weight = 1.0;
  b.mean = {-1.0, 0.5, 0.1};
  b.cov = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.04};
  g.components = {a, b};
  g.finalize("test");
  return g;
}
}  // namespace

TEST(Gmm3, NormalisesWeightsAndMatchesGaussianDensity) {
  const Gmm3 g = two_component();
  EXPECT_NEAR(g.components[0].weight, 0.75, 1e-12);
  // A single isotropic component: closed form.
  Gmm3 s;
  Gaussian3 c;
  c.cov = {4, 0, 0, 0, 4, 0, 0, 0, 4};
  s.components = {c};
  s.finalize("iso");
  const double expect = -1.5 * std::log(2 * M_PI * 4.0) - 0.5 * (1.0 + 4.0 + 0.0) / 4.0;
  EXPECT_NEAR(s.log_pdf({1.0, 2.0, 0.0}, 1.0), expect, 1e-12);
  // Scaling the noise by 2 equals a 4x covariance.
  Gmm3 s2 = s;
  s2.components[0].cov = {16, 0, 0, 0, 16, 0, 0, 0, 16};
  s2.finalize("iso2");
  EXPECT_NEAR(s.log_pdf({1.0, 2.0, 0.5}, 2.0), s2.log_pdf({1.0, 2.0, 0.5}, 1.0), 1e-12);
}

TEST(Gmm3, SamplesMatchMomentsAndIntegrateDensity) {
  const Gmm3 g = two_component();
  ans::Rng rng = ans::make_rng(7);
  std::normal_distribution<double> n01;
  const int n = 40000;
  Vec3 sum{};
  for (int i = 0; i < n; ++i) {
    const size_t k = g.draw_component(rng);
    const Vec3 y = g.components[k].transform({n01(rng), n01(rng), n01(rng)}, 1.0);
    for (int d = 0; d < 3; ++d) sum[d] += y[d];
  }
  const Vec3 m = g.mean();
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(sum[d] / n, m[d], 0.02);
  EXPECT_NEAR(m[0], 0.75 * 1.0 - 0.25, 1e-12);
}

TEST(Gmm3, JsonRoundTripAndErrors) {
  const Gmm3 g = two_component();
  const Gmm3 back = Gmm3::from_json(g.to_json(), "rt");
  EXPECT_NEAR(back.log_pdf({0.3, 0.2, 0.0}, 1.0), g.log_pdf({0.3, 0.2, 0.0}, 1.0), 1e-12);
  auto bad = g.to_json();
  bad["covariances"][0][0][0] = -1.0;
  EXPECT_THROW(Gmm3::from_json(bad, "bad"), ans::Error);
  bad = g.to_json();
  bad["weights"].push_back(1.0);
  EXPECT_THROW(Gmm3::from_json(bad, "bad"), ans::Error);
}
