#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/geometry.h"
#include "server/motion/bound_model.h"

using namespace ans::motion;

namespace {

struct Stats {
  Vec3 mean{};
  Mat3 cov{};
};

Stats sample_stats(const BoundModel& b, StepContext ctx, int n, uint64_t seed, bool odometry_error = false) {
  ans::Rng rng = ans::make_rng(seed);
  EpisodeState st;
  b.reset_episode(st, rng);
  std::vector<Vec3> xs(n);
  for (int i = 0; i < n; ++i) {
    const ans::Pose2 u = b.sample_actuation(ctx, st, rng);
    if (odometry_error) {
      const ans::Pose2 o = b.sample_odometry(ctx, u, st, rng);
      xs[i] = {o.x - u.x, o.y - u.y, ans::wrap_angle(o.theta - u.theta)};
    } else {
      xs[i] = to_vec(u);
    }
  }
  Stats s;
  for (const auto& x : xs)
    for (int d = 0; d < 3; ++d) s.mean[d] += x[d] / n;
  for (const auto& x : xs)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s.cov[i * 3 + j] += (x[i] - s.mean[i]) * (x[j] - s.mean[j]) / (n - 1);
  return s;
}

}  // namespace

TEST(BoundModel, LocobotSamplesAverageThePaperSteps) {
  const BoundModel b = MotionModel::builtin("locobot").bind({});
  StepContext ctx;
  ctx.action = Action::Forward;
  EXPECT_NEAR(sample_stats(b, ctx, 20000, 1).mean[0], 0.2457, 0.0003);
  ctx.action = Action::TurnLeft;
  EXPECT_NEAR(ans::rad2deg(sample_stats(b, ctx, 20000, 2).mean[2]), 11.26, 0.02);
  ctx.action = Action::TurnRight;
  EXPECT_NEAR(ans::rad2deg(sample_stats(b, ctx, 20000, 3).mean[2]), -11.09, 0.05);
}

TEST(BoundModel, SampledMomentsMatchEveryMixture) {
  const MotionModel m = MotionModel::builtin("locobot");
  const BoundModel b = m.bind({});
  for (int a = 0; a < kNumMoveActions; ++a) {
    StepContext ctx;
    ctx.action = static_cast<Action>(a);
    for (bool odo : {false, true}) {
      const Gmm3& g = odo ? m.actions[a].odometry : m.actions[a].actuation;
      const Stats s = sample_stats(b, ctx, 30000, 10 + a * 2 + odo, odo);
      const Vec3 mu = g.mean();
      const Mat3 cov = g.covariance();
      for (int d = 0; d < 3; ++d) {
        const double sd = std::sqrt(cov[d * 4]);
        EXPECT_NEAR(s.mean[d], mu[d], 4.0 * sd / std::sqrt(30000.0)) << "action " << a << " odo " << odo << " dim " << d;
        EXPECT_NEAR(std::sqrt(s.cov[d * 4]) / sd, 1.0, 0.03) << "action " << a << " odo " << odo << " dim " << d;
      }
      const double rho = cov[1] / std::sqrt(cov[0] * cov[4]);
      EXPECT_NEAR(s.cov[1] / std::sqrt(s.cov[0] * s.cov[4]), rho, 0.03);
    }
  }
}

TEST(BoundModel, NoiseOffGivesExactCommands) {
  BindOptions opt;
  opt.noise_multiplier = 0.0;
  const BoundModel b = MotionModel::builtin("locobot").bind({}, opt);
  ans::Rng rng = ans::make_rng(3);
  EpisodeState st;
  StepContext ctx;
  ctx.action = Action::Forward;
  ans::Pose2 u = b.sample_actuation(ctx, st, rng);
  EXPECT_EQ(u.x, 0.25);
  EXPECT_EQ(u.y, 0.0);
  EXPECT_EQ(u.theta, 0.0);
  const ans::Pose2 o = b.sample_odometry(ctx, u, st, rng);
  EXPECT_EQ(o.x, 0.25);
  ctx.action = Action::TurnLeft;
  u = b.sample_actuation(ctx, st, rng);
  EXPECT_DOUBLE_EQ(u.theta, ans::deg2rad(10.0));
  ctx.action = Action::TurnRight;
  EXPECT_DOUBLE_EQ(b.sample_actuation(ctx, st, rng).theta, -ans::deg2rad(10.0));
  ctx.action = Action::Stop;
  EXPECT_EQ(b.sample_actuation(ctx, st, rng).x, 0.0);
}

TEST(BoundModel, SlipLevelMatchesMaterialNamesThatContainIt) {
  MotionModel m = MotionModel::builtin("locobot");
  Effect e;
  e.kind = EffectKind::Slip;
  e.dependency = DependencyType::Categorical;
  e.depends_on = "floor_material";
  e.levels = {"carpet"};
  e.values = {-0.2};
  m.effects.push_back(e);
  CovariateSchema schema;
  schema.categorical.push_back({"floor_material", {"floor_tile", "floor_carpet", "Carpet"}});
  const BoundModel b = m.bind(schema);
  StepContext ctx;
  ctx.action = Action::Forward;
  for (int32_t code : {0, 1, 2}) {
    const int32_t codes[1] = {code};
    ctx.categorical_codes = codes;
    const double x = sample_stats(b, ctx, 4000, 5 + code).mean[0];
    EXPECT_NEAR(x, code == 0 ? 0.2457 : 0.8 * 0.2457, 0.002) << "code " << code;
  }
  // Slip is not seen by the encoders: on carpet the odometry still reports the full wheel motion.
  const int32_t carpet[1] = {1};
  ctx.categorical_codes = carpet;
  const Stats err = sample_stats(b, ctx, 4000, 9, true);
  EXPECT_NEAR(err.mean[0], 0.2 * 0.2457 + m.action(Action::Forward).odometry.mean()[0], 0.002);
  // A missing covariate is an error unless allowed.
  EXPECT_THROW(m.bind({}), ans::Error);
  BindOptions lax;
  lax.allow_missing_covariates = true;
  EXPECT_FALSE(m.bind({}, lax).effect_enabled(0));
}

// Sampling and likelihood come from one definition: data sampled with values v are more likely at v than at 0
// or 2v, for every effect kind.
TEST(BoundModel, LikelihoodPeaksAtTheSamplingParameters) {
  struct Case {
    const char* spec;
    std::vector<double> v;
  };
  const std::vector<Case> cases = {
      {R"({"effect":"slip","depends_on":"load","covariate_type":"numeric","center":1})", {0.03}},
      {R"({"effect":"gain","depends_on":"floor","levels":["a","b"]})", {0.02, -0.03}},
      {R"({"effect":"noise_scale","target":"odometry","depends_on":"load","covariate_type":"numeric"})", {0.3}},
      {R"({"effect":"backlash","depends_on":"previous_action"})", {0.0, 0.01, -0.02, 0.03}},
      {R"({"effect":"odometry_drift"})", {0.001, 0.0005, 0.002, 0.002, 0.001, 0.003}},
      {R"({"effect":"slope","depends_on":"heading"})", {0.002, -0.001}},
      {R"({"effect":"collision_slide","depends_on":"collided"})", {-0.5, 0.7}},
      {R"({"effect":"bias","actions":["forward"],"target":"odometry"})", {0.002, -0.001, 0.004}},
      {R"({"effect":"scale","target":"odometry"})", {0.04}},
      {R"({"effect":"mixture","actions":["forward"]})", {0.2, 0.23, 0.0, 0.02, 1e-4, 0, 0, 1e-4, 0, 1e-3}},
      // Grammar terms: each channel, form and dependence shape.
      {R"({"effect":"term","channel":"unseen","form":"scale","component":"all","depends_on":"floor","levels":["a","b"]})", {-0.04, 0.02}},
      {R"({"effect":"term","channel":"seen","form":"offset","component":"x","depends_on":"load","covariate_type":"numeric","center":1})", {-0.004, 0.006}},
      {R"({"effect":"term","channel":"odometry","form":"offset","component":"theta","depends_on":"load","covariate_type":"numeric","shape":"hinge","knot":1.2})", {0.002, 0.0, 0.01}},
      {R"({"effect":"term","channel":"unseen","form":"scale","component":"all","depends_on":"load","covariate_type":"numeric","shape":"step","knot":1.5})", {0.0, -0.06}},
      {R"({"effect":"term","channel":"unseen","form":"offset","component":"theta","depends_on":"action_x_previous","actions":["turn_left","turn_right"]})",
       {0, 0, 0.01, 0, 0, 0, 0, -0.01}},
      {R"({"effect":"term","channel":"unseen","form":"offset","component":"y","depends_on":"heading"})", {0.004, -0.003}},
      {R"({"effect":"term","channel":"unseen","form":"noise","component":"theta","depends_on":"floor","levels":["a","b"]})", {0.02, 0.005}},
      {R"({"effect":"term","channel":"seen","form":"noise","component":"all","depends_on":"collided"})", {0.8}},
      {R"({"effect":"term","channel":"odometry","form":"scale","component":"theta","actions":["turn_left","turn_right"]})", {0.05}},
      {R"({"effect":"term","channel":"unseen","form":"offset","component":"theta","actions":["forward"],"expr":"a * load^2","parameters":["a"]})", {0.004}},
      {R"({"effect":"term","channel":"unseen","form":"mode","component":"all","depends_on":"floor","levels":["a","b"]})", {0.15, 4.0, 0.0, 0.0}},
  };
  CovariateSchema schema;
  schema.numeric = {"load"};
  schema.categorical.push_back({"floor", {"a", "b"}});
  for (const auto& c : cases) {
    MotionModel m = MotionModel::builtin("locobot");
    Effect e = Effect::from_json(nlohmann::json::parse(c.spec));
    e.values = c.v;
    m.effects.push_back(e);
    BoundModel b = m.bind(schema);
    ans::Rng rng = ans::make_rng(42);
    std::uniform_real_distribution<double> unif(0.0, 1.0);
    struct Rec {
      StepContext ctx;
      ans::Pose2 u, o;
      int episode;
    };
    std::vector<double> loads(3000);
    std::vector<int32_t> floors(3000);
    std::vector<Rec> recs;
    EpisodeState st;
    Action prev = Action::Stop;
    double heading = 0.0;
    for (int i = 0; i < 3000; ++i) {
      if (i % 100 == 0) {
        b.reset_episode(st, rng);
        prev = Action::Stop;
      }
      loads[i] = 2.0 * unif(rng);
      floors[i] = unif(rng) < 0.5 ? 0 : 1;
      Rec r;
      r.episode = i / 100;
      r.ctx.action = static_cast<Action>(static_cast<int>(3 * unif(rng)) % 3);
      r.ctx.previous_action = prev;
      r.ctx.heading_rad = heading;
      r.ctx.collided = unif(rng) < 0.2;
      r.ctx.numeric = std::span<const double>(&loads[i], 1);
      r.ctx.categorical_codes = std::span<const int32_t>(&floors[i], 1);
      r.u = b.sample_actuation(r.ctx, st, rng);
      r.o = b.sample_odometry(r.ctx, r.u, st, rng);
      heading = ans::wrap_angle(heading + r.u.theta + 0.7);
      prev = r.ctx.action;
      recs.push_back(r);
    }
    const auto total = [&](double factor) {
      std::vector<double> v = c.v;
      if (e.kind == EffectKind::Mixture) v[0] *= factor;  // the mixture's weight
      else for (double& x : v) x *= factor;
      b.set_values(0, v);
      double s = 0.0;
      EpisodeState es;
      int ep = -1;
      for (const auto& r : recs) {
        if (r.episode != ep) {
          es = EpisodeState{};
          ep = r.episode;
        }
        s += b.log_likelihood(r.ctx, r.u, r.o, es).total();
      }
      return s;
    };
    const double at_truth = total(1.0);
    EXPECT_GT(at_truth, total(0.0)) << c.spec;
    EXPECT_GT(at_truth, total(2.0)) << c.spec;
    EXPECT_GT(at_truth, total(0.7)) << c.spec;
  }
}
