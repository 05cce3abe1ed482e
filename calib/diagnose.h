#pragma once
// `calib diagnose`: every candidate effect (kind x actions x target x covariate) fitted on train episodes and
// scored on held-out episodes; a greedy ladder of the significant ones.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "calib/effect_fit.h"
#include "calib/signature.h"

namespace ans::calib {

struct DiagnoseOptions {
  double bic_threshold = -15.0;           // significant: delta BIC below this (-10, less 2 ln 10 for a grammar ten times the named list) ...
  double indistinguishable_bic = 10.0;    // ... and the runner-ups within this of the best are reported as ties
  int max_effects = 3;                    // ladder length
  int refit_sweeps = 4;                   // joint refits of the ladder's effects after each rung (at most)
  int threads = 2;
  int screen_top = 40;                    // grammar candidates fitted in full after screening (plus the best of each dependence)
  // A base fitted on n_b steps (actions' fitted_on_steps) is off by its own sampling error, which a constant change
  // fitted on n_t steps absorbs: its gain is divided by 1 + n_t / n_b (the two-sample test). false: the base is exact.
  bool base_uncertainty = true;
  void validate() const;
};

struct Candidate {
  FittedEffect fit;
  double delta_bic = 0.0;          // ranks the significant candidates
  double weighed_delta_ll = 0.0;  // fit.delta_ll less what the base's own error could explain (DiagnoseOptions)
  double weighed_delta_bic = 0.0; // decides significance
  double heldout_delta_nll_per_step = 0.0;  // negative = the held-out data are better explained
  bool significant = false;
  nlohmann::json to_json() const;
};

struct LadderRow {
  std::string added;  // "" for the given model
  double train_nll_per_step = 0.0, heldout_nll_per_step = 0.0, delta_bic = 0.0;
  double drift50_m = 0.0;  // held-out open-loop translation error over 50 steps (RMS)
};

struct Diagnosis {
  double baseline_train_nll_per_step = 0.0, baseline_heldout_nll_per_step = 0.0;
  size_t train_steps = 0, heldout_steps = 0;
  size_t base_fitted_on_steps = 0;  // > 0: candidates were weighed against the base's own error (DiagnoseOptions)
  std::vector<Candidate> candidates;  // best first (delta BIC)
  std::vector<std::string> indistinguishable_from;
  ChannelEvidence evidence;               // for the chosen effect
  std::string preferred_mean_over;        // a spread change the mean change was preferred over
  std::string dependence_not_held;        // round 0's pick before its dependence failed on held-out episodes
  std::string conclusion;
  bool missing_effect_found = false;
  std::vector<LadderRow> ladder;
  motion::MotionModel fitted;  // the model with the ladder's effects
  nlohmann::json to_json(size_t max_candidates = 40) const;
};

// The candidate templates for these data (values zero; levels and covariates from the log): the named effects the
// grammar lacks and the screened grammar points.
std::vector<motion::Effect> candidate_effects(const motion::MotionModel& model, const StepSet& train,
                                              const DiagnoseOptions& opt);

// Scores one fitted effect: delta BIC on train, held-out gain (base_train / base_held: the model's step
// log-likelihoods).
Candidate score_fitted(const motion::MotionModel& model, FittedEffect fit, const StepSet& train, const StepSet& heldout,
                       const std::vector<double>& base_train, const std::vector<double>& base_held,
                       const DiagnoseOptions& opt);

// Fits and scores each candidate (in parallel); sorted best first.
std::vector<Candidate> score_candidates(const motion::MotionModel& model, const StepSet& train,
                                        const StepSet& heldout, const DiagnoseOptions& opt);

Diagnosis diagnose(const motion::MotionModel& model, const MeasurementLog& log, const std::vector<bool>& heldout_episode,
                   const DiagnoseOptions& opt);

}  // namespace ans::calib
