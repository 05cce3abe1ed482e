#include "calib/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

namespace ans::calib {

namespace {

double mahalanobis2(const motion::Vec3& r, const motion::Mat3& cov) {
  motion::Mat3 l;
  if (!motion::cholesky3(cov, l)) return 1e300;
  const motion::Vec3 z = motion::solve_lower3(l, r);
  return z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
}

struct Acc {
  double n = 0, s[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
  void add(const motion::Vec3& v) {
    ++n;
    for (int i = 0; i < 3; ++i) s[i] += v[i], s2[i] += v[i] * v[i];
  }
  nlohmann::json json() const {
    nlohmann::json mean = nlohmann::json::array(), se = nlohmann::json::array(), rmse = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      const double m = n ? s[i] / n : 0.0;
      mean.push_back(m);
      rmse.push_back(n ? std::sqrt(s2[i] / n) : 0.0);
      se.push_back(n > 1 ? std::sqrt(std::max(0.0, s2[i] / n - m * m) / n) : 0.0);
    }
    return {{"count", n}, {"mean", mean}, {"stderr", se}, {"rmse", rmse}};
  }
};

}  // namespace

std::vector<DriftError> open_loop_errors(const motion::BoundModel& b, const StepSet& d, const std::vector<int>& lengths) {
  std::vector<Pose2> mean(d.size());
  for (size_t i = 0; i < d.size(); ++i) mean[i] = motion::to_pose(b.moments(d.contexts[i], d.steps[i].u).actuation_mean);
  std::vector<DriftError> out;
  for (int L : lengths) {
    DriftError e;
    e.steps = L;
    double st = 0, sr = 0, so = 0, sor = 0, sp = 0;
    for (size_t s = 0; s + static_cast<size_t>(L) <= d.size(); ++s) {
      if (d.steps[s].episode != d.steps[s + static_cast<size_t>(L) - 1].episode) continue;
      Pose2 pred, truth, odo;
      double path = 0;
      for (size_t k = s; k < s + static_cast<size_t>(L); ++k) {
        pred = pred * mean[k];
        truth = truth * d.steps[k].u;
        odo = odo * d.steps[k].o;
        path += std::hypot(d.steps[k].u.x, d.steps[k].u.y);
      }
      const Pose2 err = truth.between(pred), oerr = truth.between(odo);
      st += err.x * err.x + err.y * err.y;
      sr += err.theta * err.theta;
      so += oerr.x * oerr.x + oerr.y * oerr.y;
      sor += oerr.theta * oerr.theta;
      sp += path;
      ++e.segments;
    }
    if (e.segments) {
      const double n = static_cast<double>(e.segments);
      e.translation_m = std::sqrt(st / n);
      e.rotation_rad = std::sqrt(sr / n);
      e.odometry_translation_m = std::sqrt(so / n);
      e.odometry_rotation_rad = std::sqrt(sor / n);
      e.path_m = sp / n;
    }
    out.push_back(e);
  }
  return out;
}

nlohmann::json compare_metrics(const motion::BoundModel& b, const StepSet& d) {
  nlohmann::json j;
  const auto ll_steps = [&] {
    std::vector<motion::StepLogLik> v(d.size());
    motion::EpisodeState st;
    int ep = -1;
    for (size_t i = 0; i < d.size(); ++i) {
      if (d.steps[i].episode != ep) st = motion::EpisodeState{}, ep = d.steps[i].episode;
      v[i] = b.log_likelihood(d.contexts[i], d.steps[i].u, d.steps[i].o, st);
    }
    return v;
  }();
  double sa = 0, so = 0;
  for (const auto& l : ll_steps) sa -= l.actuation, so -= l.odometry;
  const double n = static_cast<double>(std::max<size_t>(1, d.size()));
  j["steps"] = d.size();
  j["nll_per_step"] = {{"actuation", sa / n}, {"odometry", so / n}, {"total", (sa + so) / n}};
  // Residuals against the model's moments, per action; z-residuals (residual / model sd) for the covariate tables.
  std::array<Acc, 3> act_res, odo_res;
  std::array<double, 3> in1a{}, in2a{}, in1o{}, in2o{}, cnt{};
  const MeasurementLog& log = *d.log;
  // Residual tables: key "covariate" -> bin label -> action -> (act z, odo z)
  std::map<std::string, std::map<std::string, std::array<std::pair<Acc, Acc>, 3>>> tables;
  std::vector<std::pair<std::string, std::vector<double>>> numeric_edges;
  const auto quantile_edges = [&](const std::vector<double>& v) {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    std::vector<double> e;
    for (int q = 1; q < 5; ++q) e.push_back(s[std::min(s.size() - 1, s.size() * static_cast<size_t>(q) / 5)]);
    return e;
  };
  std::vector<std::string> num_names = log.schema.numeric;
  std::vector<std::vector<double>> num_edges;
  for (size_t c = 0; c < num_names.size(); ++c) {
    std::vector<double> v;
    for (const auto& ctx : d.contexts)
      if (std::isfinite(ctx.numeric[c])) v.push_back(ctx.numeric[c]);
    num_edges.push_back(v.empty() ? std::vector<double>{} : quantile_edges(v));
  }
  std::vector<double> times;
  for (const auto& ctx : d.contexts) times.push_back(ctx.time_s);
  const auto time_edges = times.empty() ? std::vector<double>{} : quantile_edges(times);
  const auto bin_label = [](const std::vector<double>& edges, double x) {
    size_t k = 0;
    while (k < edges.size() && x >= edges[k]) ++k;
    char buf[64];
    if (k == 0) std::snprintf(buf, sizeof buf, "%d: < %.4g", 0, edges.empty() ? 0.0 : edges[0]);
    else if (k == edges.size()) std::snprintf(buf, sizeof buf, "%zu: >= %.4g", k, edges.back());
    else std::snprintf(buf, sizeof buf, "%zu: %.4g..%.4g", k, edges[k - 1], edges[k]);
    return std::string(buf);
  };
  for (size_t i = 0; i < d.size(); ++i) {
    const auto& ctx = d.contexts[i];
    const int a = motion::index_of(ctx.action);
    const motion::StepMoments m = b.moments(ctx, d.steps[i].u);
    const motion::Vec3 u = motion::to_vec(d.steps[i].u), o = motion::to_vec(d.steps[i].o);
    motion::Vec3 ra, ro, za, zo;
    for (int k = 0; k < 3; ++k) {
      ra[k] = u[k] - m.actuation_mean[k];
      double e = o[k] - u[k];
      if (k == 2) e = wrap_angle(e);
      ro[k] = e - m.odometry_error_mean[k];
      za[k] = ra[k] / std::sqrt(m.actuation_cov[k * 4]);
      zo[k] = ro[k] / std::sqrt(m.odometry_error_cov[k * 4]);
    }
    act_res[a].add(ra);
    odo_res[a].add(ro);
    const double da = mahalanobis2(ra, m.actuation_cov), dob = mahalanobis2(ro, m.odometry_error_cov);
    ++cnt[a];
    in1a[a] += da <= 1.0, in2a[a] += da <= 4.0, in1o[a] += dob <= 1.0, in2o[a] += dob <= 4.0;
    const auto add = [&](const std::string& cov, const std::string& bin) {
      auto& cell = tables[cov][bin][a];
      cell.first.add(za);
      cell.second.add(zo);
    };
    for (size_t c = 0; c < num_names.size(); ++c)
      if (std::isfinite(ctx.numeric[c])) add(num_names[c], bin_label(num_edges[c], ctx.numeric[c]));
    for (size_t c = 0; c < log.schema.categorical.size(); ++c) {
      const int32_t code = ctx.categorical_codes[c];
      add(log.schema.categorical[c].name, code >= 0 ? log.schema.categorical[c].levels[static_cast<size_t>(code)] : "?");
    }
    add("previous_action", motion::is_move(ctx.previous_action) ? std::string(motion::action_name(ctx.previous_action)) : "start");
    {
      const int hb = static_cast<int>(std::floor((wrap_angle(ctx.heading_rad) + kPi) / (kPi / 4))) % 8;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%d: %d..%d deg", hb, -180 + 45 * hb, -135 + 45 * hb);
      add("heading", buf);
    }
    if (log.has_t) add("time", bin_label(time_edges, ctx.time_s));
    if (log.has_collided) add("collided", ctx.collided ? "1" : "0");
  }
  nlohmann::json per_action;
  for (int a = 0; a < motion::kNumMoveActions; ++a) {
    if (cnt[a] == 0) continue;
    per_action[std::string(motion::action_name(static_cast<motion::Action>(a)))] = {
        {"actuation_residual", act_res[a].json()},
        {"odometry_residual", odo_res[a].json()},
        {"calibration",
         {{"actuation_inside_1sigma", in1a[a] / cnt[a]}, {"actuation_inside_2sigma", in2a[a] / cnt[a]},
          {"odometry_inside_1sigma", in1o[a] / cnt[a]}, {"odometry_inside_2sigma", in2o[a] / cnt[a]},
          {"expected_inside_1sigma", 0.1987}, {"expected_inside_2sigma", 0.7385}}}};
  }
  j["components"] = {"x_m", "y_m", "theta_rad"};
  j["per_action"] = per_action;
  nlohmann::json drift = nlohmann::json::array();
  for (const auto& e : open_loop_errors(b, d, {1, 2, 5, 10, 20, 50, 100}))
    drift.push_back({{"steps", e.steps}, {"segments", e.segments}, {"model_translation_rms_m", e.translation_m},
                     {"model_rotation_rms_rad", e.rotation_rad}, {"mean_path_m", e.path_m},
                     {"model_relative_translation", e.path_m > 0 ? e.translation_m / e.path_m : 0.0},
                     {"odometry_translation_rms_m", e.odometry_translation_m},
                     {"odometry_rotation_rms_rad", e.odometry_rotation_rad}});
  j["open_loop_drift"] = drift;
  nlohmann::json res;
  for (const auto& [cov, bins] : tables) {
    nlohmann::json jb;
    for (const auto& [bin, acts] : bins) {
      nlohmann::json ja;
      for (int a = 0; a < motion::kNumMoveActions; ++a)
        if (acts[a].first.n > 0)
          ja[std::string(motion::action_name(static_cast<motion::Action>(a)))] = {
              {"actuation_z", acts[a].first.json()}, {"odometry_z", acts[a].second.json()}};
      jb[bin] = ja;
    }
    res[cov] = jb;
  }
  j["residual_z_by_covariate"] = res;
  return j;
}

}  // namespace ans::calib
