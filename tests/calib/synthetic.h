#pragma once
// Synthetic measurement logs for the calibration tests: random actions and covariates, poses from a model.
#include <string>
#include <vector>

#include "calib/log.h"
#include "calib/simulate.h"

namespace ans::calib::synth {

struct CovSpec {
  std::string name;
  bool categorical = false;
  std::vector<std::string> levels;  // categorical: changes every ~25 steps
  double mean = 0.0, sd = 1.0;      // numeric: per-episode offset + slow random walk
  std::string correlated_with{};    // numeric: rho 0.6 with that numeric column
};

// episodes x steps_per_episode rows; actions: forward 50 %, turns 25 % each; t (0.5 s a step); collided on
// about 15 % of forward steps when with_collided.
inline MeasurementLog make_like(const std::vector<CovSpec>& covs, int episodes, int steps_per_episode, uint64_t seed,
                                bool with_collided = false) {
  MeasurementLog log;
  log.files = {"synthetic"};
  log.has_t = true;
  log.has_collided = with_collided;
  for (const auto& c : covs) {
    log.covariate_order.push_back(c.name);
    if (c.categorical) log.schema.categorical.push_back({c.name, c.levels});
    else log.schema.numeric.push_back(c.name);
  }
  Rng rng = make_rng(seed, 999);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01;
  const size_t nn = log.schema.numeric.size(), nc = log.schema.categorical.size();
  for (int e = 0; e < episodes; ++e) {
    log.episodes.push_back({"ep" + std::to_string(e), 0, static_cast<int>(log.rows.size()), steps_per_episode + 1});
    std::vector<double> num(nn);
    std::vector<int32_t> code(nc);
    std::vector<double> walk(nn);
    for (size_t i = 0; i < nn; ++i) walk[i] = n01(rng) * 0.8;
    for (size_t i = 0; i < nc; ++i) code[i] = static_cast<int32_t>(u01(rng) * log.schema.categorical[i].levels.size());
    for (int s = 0; s <= steps_per_episode; ++s) {
      LogRow row;
      row.episode = e;
      row.step = s;
      row.t = 0.5 * s;
      if (s > 0) {
        const double r = u01(rng);
        row.action = r < 0.5 ? motion::Action::Forward : r < 0.75 ? motion::Action::TurnLeft : motion::Action::TurnRight;
        row.collided = with_collided && row.action == motion::Action::Forward && u01(rng) < 0.15;
      }
      size_t ni = 0, ci = 0;
      for (const auto& c : covs) {
        if (c.categorical) {
          if (u01(rng) < 0.04) code[ci] = static_cast<int32_t>(u01(rng) * c.levels.size());
          ++ci;
        } else {
          walk[ni] = 0.98 * walk[ni] + 0.2 * n01(rng);
          num[ni] = c.mean + c.sd * walk[ni];
          ++ni;
        }
      }
      // Correlated decoys follow their partner.
      for (size_t k = 0, n2 = 0; k < covs.size(); ++k) {
        if (covs[k].categorical) continue;
        if (!covs[k].correlated_with.empty()) {
          const int j = log.schema.numeric_index(covs[k].correlated_with);
          const auto& p = covs[static_cast<size_t>(std::find_if(covs.begin(), covs.end(), [&](const CovSpec& c) { return c.name == covs[k].correlated_with; }) - covs.begin())];
          num[n2] = covs[k].mean + covs[k].sd * (0.6 * (num[static_cast<size_t>(j)] - p.mean) / p.sd + 0.8 * n01(rng));
        }
        ++n2;
      }
      log.rows.push_back(row);
      log.numeric.insert(log.numeric.end(), num.begin(), num.end());
      log.codes.insert(log.codes.end(), code.begin(), code.end());
    }
  }
  return log;
}

// Marks the last `heldout_fraction` of episodes as held-out.
inline std::vector<bool> heldout_split(const MeasurementLog& log, double heldout_fraction = 0.3) {
  std::vector<bool> h(log.episodes.size(), false);
  const size_t first = static_cast<size_t>(static_cast<double>(log.episodes.size()) * (1.0 - heldout_fraction));
  for (size_t i = first; i < h.size(); ++i) h[i] = true;
  return h;
}

}  // namespace ans::calib::synth
