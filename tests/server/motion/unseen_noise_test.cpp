// The closed-form likelihood of unseen noise against the 6-D Gaussian it must equal for one component each, and
// the grammar's unseen noise as sampled against its likelihood.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>

#include "server/motion/bound_model.h"
#include "server/motion/unseen_noise.h"

using namespace ans;
using namespace ans::motion;

namespace {

Gaussian3 random_gaussian(Rng& rng, double sd) {
  std::normal_distribution<double> n01;
  Eigen::Matrix3d a;
  for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = n01(rng) * sd;
  const Eigen::Matrix3d c = a * a.transpose() + Eigen::Matrix3d::Identity() * sd * sd * 0.1;
  Gaussian3 g;
  for (int i = 0; i < 3; ++i) g.mean[static_cast<size_t>(i)] = n01(rng) * sd;
  for (int i = 0; i < 9; ++i) g.cov[static_cast<size_t>(i)] = c(i / 3, i % 3);
  g.finalize("test");
  return g;
}

double log_gauss(const Eigen::VectorXd& x, const Eigen::VectorXd& m, const Eigen::MatrixXd& c) {
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  const Eigen::VectorXd d = x - m;
  const Eigen::VectorXd z = llt.matrixL().solve(d);
  double ld = 0;
  for (int i = 0; i < c.rows(); ++i) ld += 2 * std::log(llt.matrixL()(i, i));
  return -0.5 * z.squaredNorm() - 0.5 * ld - 0.5 * static_cast<double>(c.rows()) * std::log(2 * kPi);
}

}  // namespace

TEST(UnseenNoise, EqualsTheJointGaussianForOneComponentEach) {
  Rng rng = make_rng(5, 0);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 50; ++trial) {
    Gmm3 a, b;
    a.components = {random_gaussian(rng, 0.01)};
    b.components = {random_gaussian(rng, 0.003)};
    a.finalize("a");
    b.finalize("b");
    Vec3 x, y, d1, d2, var;
    for (size_t i = 0; i < 3; ++i) {
      x[i] = a.components[0].mean[i] + n01(rng) * 0.01;
      y[i] = b.components[0].mean[i] + n01(rng) * 0.003;
      d1[i] = 1.0 + 0.1 * n01(rng);
      d2[i] = 1.0 + 0.05 * n01(rng);
      var[i] = (trial % 4 == 0 && i == 1) ? 0.0 : std::pow(0.004 * (1 + std::abs(n01(rng))), 2);  // some absent
    }
    Mat3 V{};
    for (size_t i = 0; i < 3; ++i) V[i * 4] = var[i];
    if (trial % 2 == 1) {  // a full covariance: correlated components
      V[1] = V[3] = 0.5 * std::sqrt(V[0] * V[4]);
      V[5] = V[7] = -0.3 * std::sqrt(V[4] * V[8]);
    }
    const JointLogLik got = unseen_noise_log_likelihood({&a}, {&b}, x, y, d1, d2, V);
    // x = u0 + D1 eta, y = e0 - D2 eta with u0 ~ A, e0 ~ B, eta ~ N(0, V).
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 6);
    Eigen::VectorXd m(6), v(6);
    for (int i = 0; i < 3; ++i) {
      m(i) = a.components[0].mean[static_cast<size_t>(i)];
      m(3 + i) = b.components[0].mean[static_cast<size_t>(i)];
      v(i) = x[static_cast<size_t>(i)];
      v(3 + i) = y[static_cast<size_t>(i)];
      for (int j = 0; j < 3; ++j) {
        C(i, j) = a.components[0].cov[static_cast<size_t>(i * 3 + j)];
        C(3 + i, 3 + j) = b.components[0].cov[static_cast<size_t>(i * 3 + j)];
      }
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const size_t si = static_cast<size_t>(i), sj = static_cast<size_t>(j);
        const double vij = V[si * 3 + sj];
        C(i, j) += d1[si] * d1[sj] * vij;
        C(3 + i, 3 + j) += d2[si] * d2[sj] * vij;
        C(i, 3 + j) -= d1[si] * d2[sj] * vij;
        C(3 + j, i) -= d1[si] * d2[sj] * vij;
      }
    EXPECT_NEAR(got.total, log_gauss(v, m, C), 1e-6) << "trial " << trial;
    EXPECT_NEAR(got.actuation, log_gauss(v.head(3), m.head(3), C.topLeftCorner(3, 3)), 1e-6) << "trial " << trial;
  }
}

// Mixtures with per-component scales and an extra mode, against the 6-D Gaussians of every pair summed in Eigen.
// Every fourth trial gives the odometry a covariance 1e4 times smaller than the unseen noise, where the blockwise
// factorisation must stay as accurate as the 6-D one.
TEST(UnseenNoise, EqualsTheSumOverPairsForScaledMixturesWithAnExtraMode) {
  Rng rng = make_rng(11, 0);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> u01(0.2, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const bool tiny = trial % 4 == 3;
    Gmm3 a, b;
    for (int k = 0; k < 1 + trial % 3; ++k) {
      a.components.push_back(random_gaussian(rng, 0.01));
      a.components.back().weight = u01(rng);
    }
    for (int k = 0; k < 1 + (trial / 3) % 3; ++k) {
      b.components.push_back(random_gaussian(rng, tiny ? 4e-5 : 0.003));
      b.components.back().weight = u01(rng);
    }
    for (Gmm3* g : {&a, &b}) {
      double w = 0;
      for (const auto& c : g->components) w += c.weight;
      for (auto& c : g->components) c.weight /= w;
      g->finalize("mixture");
    }
    const Gaussian3 extra = random_gaussian(rng, 0.02);
    MixtureView va{&a}, vb{&b};
    for (size_t i = 0; i < 3; ++i) {
      va.scale[i] = 0.5 + u01(rng);
      vb.scale[i] = 0.5 + u01(rng);
    }
    if (trial % 2 == 0) {
      va.extra = &extra;
      va.extra_w = 0.1;
    }
    Vec3 x, y, d1, d2;
    Mat3 V{};
    for (size_t i = 0; i < 3; ++i) {
      x[i] = a.components[0].mean[i] + n01(rng) * 0.01;
      y[i] = b.components[0].mean[i] + n01(rng) * (tiny ? 4e-5 : 0.003);
      d1[i] = 1.0 + 0.1 * n01(rng);
      d2[i] = 1.0 + 0.05 * n01(rng);
      V[i * 4] = std::pow(0.004 * (1 + std::abs(n01(rng))), 2);
    }
    V[1] = V[3] = 0.4 * std::sqrt(V[0] * V[4]);
    const JointLogLik got = unseen_noise_log_likelihood(va, vb, x, y, d1, d2, V);

    // The components as the view scales them, then every pair's 6-D Gaussian.
    const auto scaled = [](const MixtureView& m) {
      std::vector<std::pair<double, Gaussian3>> out;
      const double keep = m.extra ? 1.0 - m.extra_w : 1.0;
      const auto add = [&](const Gaussian3& g, double w) {
        Gaussian3 s = g;
        for (size_t i = 0; i < 3; ++i)
          for (size_t j = 0; j < 3; ++j) s.cov[i * 3 + j] *= m.scale[i] * m.scale[j];
        out.push_back({w, s});
      };
      for (const auto& g : m.gmm->components) add(g, g.weight * keep);
      if (m.extra) add(*m.extra, m.extra_w);
      return out;
    };
    const auto ca = scaled(va), cb = scaled(vb);
    std::vector<double> joint, marg;
    for (const auto& [wa, ga] : ca) {
      Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 6);
      Eigen::VectorXd m(6), v(6);
      for (int i = 0; i < 3; ++i) {
        v(i) = x[static_cast<size_t>(i)];
        v(3 + i) = y[static_cast<size_t>(i)];
        m(i) = ga.mean[static_cast<size_t>(i)];
        for (int j = 0; j < 3; ++j) {
          const size_t si = static_cast<size_t>(i), sj = static_cast<size_t>(j), k = si * 3 + sj;
          C(i, j) = ga.cov[k] + d1[si] * d1[sj] * V[k];
          C(i, 3 + j) = C(3 + j, i) = -d1[si] * d2[sj] * V[k];
        }
      }
      marg.push_back(std::log(wa) + log_gauss(v.head(3), m.head(3), C.topLeftCorner(3, 3)));
      for (const auto& [wb, gb] : cb) {
        for (int i = 0; i < 3; ++i) {
          m(3 + i) = gb.mean[static_cast<size_t>(i)];
          for (int j = 0; j < 3; ++j) {
            const size_t si = static_cast<size_t>(i), sj = static_cast<size_t>(j), k = si * 3 + sj;
            C(3 + i, 3 + j) = gb.cov[k] + d2[si] * d2[sj] * V[k];
          }
        }
        joint.push_back(std::log(wa) + std::log(wb) + log_gauss(v, m, C));
      }
    }
    EXPECT_NEAR(got.total, log_sum_exp(joint.data(), joint.size()), 1e-6) << "trial " << trial;
    EXPECT_NEAR(got.actuation, log_sum_exp(marg.data(), marg.size()), 1e-6) << "trial " << trial;
  }
}

TEST(UnseenNoise, SampledStepsAreLikeliestUnderTheirOwnChannel) {
  // A grammar term of unseen heading noise: samples scored by the model that made them beat the same noise put in
  // the seen channel (the encoders would follow it) or in the odometry channel (the truth would not move).
  const auto with = [](const char* channel, const char* form_value) {
    MotionModel m = MotionModel::builtin("locobot");
    m.effects.push_back(Effect::from_json(nlohmann::json::parse(std::string(R"({"effect":"term","channel":")") + channel +
                                                               R"(","form":"noise","component":"theta","values":[[)" +
                                                               form_value + "]]}")));
    return m;
  };
  const MotionModel truth = with("unseen", "0.01");
  const BoundModel b = truth.bind({});
  Rng rng = make_rng(3, 0);
  std::vector<std::pair<Pose2, Pose2>> steps;
  double spread_u = 0, spread_e = 0, cross = 0;
  EpisodeState st;
  for (int i = 0; i < 3000; ++i) {
    StepContext ctx;
    ctx.action = i % 3 == 0 ? Action::Forward : i % 3 == 1 ? Action::TurnLeft : Action::TurnRight;
    const Pose2 u = b.sample_actuation(ctx, st, rng);
    const Pose2 o = b.sample_odometry(ctx, u, st, rng);
    steps.push_back({u, o});
    if (ctx.action == Action::Forward) {
      const double e = wrap_angle(o.theta - u.theta);
      spread_u += u.theta * u.theta;
      spread_e += e * e;
      cross += u.theta * e;
    }
  }
  // The signature: the heading noise appears in both with opposite signs.
  EXPECT_LT(cross / std::sqrt(spread_u * spread_e), -0.8);
  const auto score = [&](const MotionModel& m) {
    const BoundModel bm = m.bind({});
    double s = 0;
    EpisodeState es;
    for (size_t i = 0; i < steps.size(); ++i) {
      StepContext ctx;
      ctx.action = i % 3 == 0 ? Action::Forward : i % 3 == 1 ? Action::TurnLeft : Action::TurnRight;
      s += bm.log_likelihood(ctx, steps[i].first, steps[i].second, es).total();
    }
    return s;
  };
  const double own = score(truth);
  double best_other = -1e300;
  for (const char* ch : {"seen", "odometry"})
    for (const char* v : {"0.25", "0.5", "1", "1.5", "2", "3", "4"}) best_other = std::max(best_other, score(with(ch, v)));
  EXPECT_GT(own, best_other + 100);
  EXPECT_GT(own, score(MotionModel::builtin("locobot")) + 100);
}

TEST(UnseenNoise, TheDriftFilterScoresTheSameStepsAlikeWhenTheWalkVanishes) {
  // The odometry-drift path conditions the odometry error on the actuation under unseen noise; with a vanishing
  // random walk it must give the joint likelihood of the path without drift.
  MotionModel m = MotionModel::builtin("locobot");
  m.actions[0].unseen_cov = {4e-6, 1e-6, 0, 1e-6, 3e-6, 2e-6, 0, 2e-6, 9e-6};
  m.effects.push_back(Effect::from_json(nlohmann::json::parse(
      R"({"effect":"term","channel":"unseen","form":"noise","component":"theta","actions":["turn_left"],"values":[[0.004]]})")));
  MotionModel with_drift = m;
  with_drift.effects.push_back(Effect::from_json(nlohmann::json::parse(R"({"effect":"odometry_drift","values":[[1e-9,1e-9,1e-9]]})")));
  const BoundModel a = m.bind({}), b = with_drift.bind({});
  Rng rng = make_rng(9, 0);
  EpisodeState sa, sb, ss;
  for (int i = 0; i < 200; ++i) {
    StepContext ctx;
    ctx.action = i % 3 == 0 ? Action::Forward : i % 3 == 1 ? Action::TurnLeft : Action::TurnRight;
    const Pose2 u = a.sample_actuation(ctx, ss, rng);
    const Pose2 o = a.sample_odometry(ctx, u, ss, rng);
    const StepLogLik la = a.log_likelihood(ctx, u, o, sa), lb = b.log_likelihood(ctx, u, o, sb);
    EXPECT_NEAR(la.actuation, lb.actuation, 1e-6) << i;
    EXPECT_NEAR(la.odometry, lb.odometry, 1e-4) << i;
  }
}
