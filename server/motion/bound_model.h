#pragma once
// The per-step API used by the simulator and calib: no allocation, no string lookups after bind().
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/rng.h"
#include "server/motion/expression.h"
#include "server/motion/model.h"

namespace ans::motion {

// The covariates a caller provides, by name; StepContext carries their values in the same order.
struct CovariateSchema {
  struct Categorical {
    std::string name;
    std::vector<std::string> levels;  // StepContext code i means levels[i]; -1 = unknown
  };
  std::vector<std::string> numeric;
  std::vector<Categorical> categorical;
  int numeric_index(std::string_view name) const;      // -1 if absent
  int categorical_index(std::string_view name) const;  // -1 if absent
};

struct BindOptions {
  double noise_multiplier = 1.0;  // 0: no noise and no effects (exactly the commanded 0.25 m / 10 deg)
  // false: an effect whose covariate the schema lacks is an error; true: that effect is disabled (warned).
  bool allow_missing_covariates = false;
  void validate() const;
};

struct StepContext {
  Action action = Action::Forward;
  Action previous_action = Action::Stop;  // Stop = no previous motion (episode start): level "start"
  double heading_rad = 0.0;               // world-frame heading before the step
  double time_s = 0.0;
  bool collided = false;                  // this step was blocked
  std::span<const double> numeric;        // per CovariateSchema::numeric (NaN = unknown: no effect)
  std::span<const int32_t> categorical_codes;  // per CovariateSchema::categorical
};

// Per-episode state; plain data, reset by BoundModel::reset_episode.
struct EpisodeState {
  Vec3 drift{};       // sampled odometry random walk
  Vec3 drift_mean{};  // filtered estimate of it (likelihood)
  Mat3 drift_cov{};
  Vec3 wheel{};       // last sample_actuation: the motion the encoders see
  Vec3 attempted{};   // last sample_actuation: the true motion before any collision
};

struct StepLogLik {
  double actuation = 0.0;  // log p(true increment | context)
  double odometry = 0.0;   // log p(odometry increment | true increment, context, past odometry of the episode)
  double total() const { return actuation + odometry; }
};

struct StepMoments {
  Vec3 actuation_mean{};
  Mat3 actuation_cov{};
  Vec3 odometry_error_mean{};  // of odometry increment - true increment, given the true increment
  Mat3 odometry_error_cov{};
};

inline Vec3 to_vec(const Pose2& p) { return {p.x, p.y, p.theta}; }
inline Pose2 to_pose(const Vec3& v) { return {v[0], v[1], (v[2] > -kPi && v[2] <= kPi) ? v[2] : wrap_angle(v[2])}; }

class BoundModel {
 public:
  void reset_episode(EpisodeState& state, Rng& rng) const;
  // The true increment the robot attempts (robot frame). Stop: identity.
  Pose2 sample_actuation(const StepContext& ctx, EpisodeState& state, Rng& rng) const;
  // The odometry increment, given the true increment that happened (after collisions).
  Pose2 sample_odometry(const StepContext& ctx, const Pose2& true_increment, EpisodeState& state, Rng& rng) const;
  // Log-likelihood of a measured step; advances the odometry-drift filter in state. Not for Stop.
  StepLogLik log_likelihood(const StepContext& ctx, const Pose2& true_increment, const Pose2& odometry_increment,
                            EpisodeState& state) const;
  StepMoments moments(const StepContext& ctx, const Pose2& true_increment) const;

  double noise_multiplier() const { return noise_multiplier_; }
  const MotionModel& model() const { return model_; }
  bool effect_enabled(size_t i) const { return bound_[i].enabled; }
  bool has_drift() const { return drift_effect_ >= 0; }
  // For fitting: replaces effect i's values in place (same size); no re-bind, no allocation.
  void set_values(size_t effect_index, std::span<const double> values);
  // Which block (level) of effect i applies at this step; -1 when the effect does not apply.
  int effect_block(size_t effect_index, const StepContext& ctx) const;
  // The step mapped back into the base mixtures' space under all effects but odometry drift (for EM).
  struct Nominal {
    Vec3 actuation{};
    Vec3 actuation_scale{1.0, 1.0, 1.0};
    Vec3 odometry{};
    Vec3 odometry_scale{1.0, 1.0, 1.0};
  };
  Nominal nominal(const StepContext& ctx, const Pose2& true_increment, const Pose2& odometry_increment) const;

 private:
  friend class MotionModel;
  struct BoundEffect {
    bool enabled = true;
    int covariate = -1;                // numeric or categorical column index in the schema
    std::vector<int16_t> code_block;   // categorical code -> block (-1: none)
    std::array<int16_t, 4> prev_block{{-1, -1, -1, -1}};  // previous action index (3 = start) -> block
    std::array<int16_t, 12> pair_block{};                   // ActionPrevious: action * 4 + previous -> block
    std::vector<Gaussian3> mixture;    // per block, finalized (mixture effects)
    std::shared_ptr<const Expression> expr;  // Expression dependence
  };
  struct Transforms;
  void transforms(const StepContext& ctx, Transforms& t) const;
  bool locate(size_t i, const StepContext& ctx, int& block, double& x) const;
  void refresh_effect(size_t i);

  StepLogLik likelihood(const StepContext& ctx, const Transforms& t, const Pose2& true_increment,
                        const Pose2& odometry_increment, EpisodeState& state) const;

  MotionModel model_;
  std::vector<BoundEffect> bound_;
  std::array<Vec3, kNumMoveActions> base_sd_{};  // per action: sd of the actuation (mixture + unseen), for modes
  int drift_effect_ = -1;
  double noise_multiplier_ = 1.0;
};

}  // namespace ans::motion
