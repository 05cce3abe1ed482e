// `ans calib compare|diagnose|fit|simulate`: calibrate the motion model against measurement logs.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/ans/commands.h"
#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "calib/metrics.h"
#include "calib/report.h"
#include "calib/simulate.h"
#include "common/error.h"
#include "common/files.h"
#include "common/log.h"

namespace ans::cli {

namespace {

struct CalibArgs {
  std::string model = "locobot";
  std::vector<std::string> logs, heldout, adds;
  std::string report, out, like;
  uint64_t seed = 1;
  bool skip_bad = false, refit_base = false, exact_base = false;
  int max_effects = 3, threads = 2, max_components = 4;
};

std::vector<std::string> skip_notes(const calib::MeasurementLog& log) {
  std::vector<std::string> n;
  if (log.skipped_rows) {
    n.push_back("Skipped " + std::to_string(log.skipped_rows) + " bad rows (--skip-bad).");
    for (const auto& r : log.skip_reasons) n.push_back("skipped: " + r);
  }
  return n;
}

// Measured truth of the first chosen episode and the model's replay of it from the same start.
std::vector<calib::Trajectory> trajectories(const calib::MeasurementLog& log, int episode,
                                            const std::vector<std::pair<std::string, const motion::MotionModel*>>& models) {
  std::vector<calib::Trajectory> out;
  if (episode < 0) return out;
  const auto& ep = log.episodes[static_cast<size_t>(episode)];
  calib::Trajectory t{"measured " + ep.name, {}};
  for (int r = ep.first_row; r < ep.first_row + ep.num_rows; ++r) t.poses.push_back(log.rows[static_cast<size_t>(r)].T_world_robot);
  out.push_back(t);
  for (const auto& [name, m] : models) {
    const auto sim = calib::simulate(*m, log, 7);
    calib::Trajectory s{"simulated: " + name, {}};
    for (int r = ep.first_row; r < ep.first_row + ep.num_rows; ++r) s.poses.push_back(sim.rows[static_cast<size_t>(r)].T_world_robot);
    out.push_back(s);
  }
  return out;
}

void write_report(const std::string& dir, const calib::ReportInput& in) {
  write_text_file(std::filesystem::path(dir) / "report.html", calib::report_html(in));
}

void run_compare(const CalibArgs& a) {
  const auto model = motion::MotionModel::resolve(a.model);
  const auto log = calib::read_logs(a.logs, a.skip_bad);
  const auto set = calib::make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  auto j = calib::compare_metrics(model.bind(log.schema), set);
  j["model"] = model.name;
  j["skipped_rows"] = log.skipped_rows;
  if (!a.report.empty()) {
    write_json_file(std::filesystem::path(a.report) / "compare.json", j);
    calib::ReportInput in;
    in.title = "ans calib compare: " + model.name;
    char buf[200];
    std::snprintf(buf, sizeof buf, "%zu steps; NLL per step %.4f (actuation %.4f, odometry %.4f).", set.size(),
                  j["nll_per_step"]["total"].get<double>(), j["nll_per_step"]["actuation"].get<double>(),
                  j["nll_per_step"]["odometry"].get<double>());
    in.summary = buf;
    in.notes = skip_notes(log);
    in.compare = &j;
    in.trajectories = trajectories(log, 0, {{model.name, &model}});
    write_report(a.report, in);
  }
  nlohmann::json summary = {{"steps", j["steps"]}, {"nll_per_step", j["nll_per_step"]}, {"skipped_rows", log.skipped_rows},
                            {"open_loop_drift", j["open_loop_drift"]}};
  std::printf("%s\n", summary.dump(1).c_str());
}

void run_diagnose(const CalibArgs& a) {
  const auto model = motion::MotionModel::resolve(a.model);
  std::vector<std::string> files = a.logs;
  files.insert(files.end(), a.heldout.begin(), a.heldout.end());
  const auto log = calib::read_logs(files, a.skip_bad);
  std::vector<bool> held(log.episodes.size());
  for (size_t e = 0; e < held.size(); ++e) held[e] = log.episodes[e].file >= static_cast<int>(a.logs.size());
  calib::DiagnoseOptions opt;
  opt.max_effects = a.max_effects;
  opt.threads = a.threads;
  opt.base_uncertainty = !a.exact_base;
  const calib::Diagnosis d = calib::diagnose(model, log, held, opt);
  auto j = d.to_json();
  j["model"] = model.name;
  j["skipped_rows"] = log.skipped_rows;
  write_json_file(std::filesystem::path(a.report) / "diagnosis.json", j);
  d.fitted.save(std::filesystem::path(a.report) / "fitted_model.json");
  const auto held_set = calib::make_step_set(log, held);
  const auto cmp = calib::compare_metrics(model.bind(log.schema), held_set);
  const auto cmp_fit = calib::compare_metrics(d.fitted.bind(log.schema), held_set);
  calib::ReportInput in;
  in.title = "ans calib diagnose: " + model.name;
  in.summary = d.conclusion;
  in.notes = skip_notes(log);
  in.notes.push_back("Residual tables and plots are on the held-out logs (" + std::to_string(d.heldout_steps) +
                     " steps); fits on the train logs (" + std::to_string(d.train_steps) + " steps).");
  in.compare = &cmp;
  in.compare_fitted = &cmp_fit;
  in.diagnosis = &j;
  int first_held = -1;
  for (size_t e = 0; e < held.size(); ++e)
    if (held[e]) { first_held = static_cast<int>(e); break; }
  in.trajectories = trajectories(log, first_held, {{"given model", &model}, {"fitted model", &d.fitted}});
  write_report(a.report, in);
  std::printf("%s\n", d.conclusion.c_str());
  for (size_t i = 0; i < d.candidates.size() && i < 5; ++i)
    std::printf("%zu. %-55s delta BIC %10.1f  held-out dNLL/step %+.5f%s\n", i + 1, d.candidates[i].fit.effect.label().c_str(),
                d.candidates[i].delta_bic, d.candidates[i].heldout_delta_nll_per_step, d.candidates[i].significant ? "  *" : "");
  std::printf("wrote %s/diagnosis.json, report.html, fitted_model.json\n", a.report.c_str());
}

nlohmann::json parse_spec(const std::string& s) {
  try {
    if (!s.empty() && s[0] == '@') return read_json_file(s.substr(1));
    return nlohmann::json::parse(s);
  } catch (const nlohmann::json::exception& e) {
    throw Error("--add '" + s.substr(0, 60) + "': not valid JSON: " + e.what());
  }
}

void run_fit(const CalibArgs& a) {
  const auto model = motion::MotionModel::resolve(a.model);
  const auto log = calib::read_logs(a.logs, a.skip_bad);
  std::vector<motion::Effect> adds;
  for (const auto& s : a.adds) {
    auto j = parse_spec(s);
    if (j.contains("spec")) j = j["spec"];  // a whole diagnose candidate
    adds.push_back(motion::Effect::from_json(j));
  }
  const auto train = calib::make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  motion::MotionModel base = model;
  if (a.refit_base) {
    calib::BaseFitOptions bo;
    bo.max_components = a.max_components;
    const auto br = calib::refit_base(model, train, bo);
    base = br.model;
    for (const auto& c : br.choices) {
      std::printf("%-26s %zu steps, held-out log-likelihood per step by components:", c.what.c_str(), c.steps);
      for (double v : c.heldout_ll_per_step) std::printf(" %.3f", v);
      std::printf(" -> %d\n", c.chosen);
    }
  }
  const auto r = calib::fit_model(base, adds, train);
  r.model.save(a.out);
  for (const auto& f : r.fits) {
    const auto j = f.effect.to_json();
    std::printf("%s: train log-likelihood +%.2f, %d params\n  values %s\n  95%% intervals %s\n", f.effect.label().c_str(),
                f.delta_ll, f.num_params, j["values"].dump().c_str(), j.value("intervals_95", nlohmann::json()).dump().c_str());
  }
  std::printf("wrote %s\n", a.out.c_str());
}

void run_simulate(const CalibArgs& a) {
  const auto model = motion::MotionModel::resolve(a.model);
  const auto like = calib::read_logs({a.like}, a.skip_bad);
  calib::write_log(a.out, calib::simulate(model, like, a.seed));
  std::printf("wrote %s (%zu rows)\n", a.out.c_str(), like.rows.size());
}

}  // namespace

void add_calib_command(CLI::App& app) {
  auto args = std::make_shared<CalibArgs>();
  auto* calib = app.add_subcommand("calib", "Calibrate the motion model against measurement logs (docs/CALIBRATION.md)");
  calib->require_subcommand(1);
  const auto common = [&](CLI::App* c, bool logs) {
    c->add_option("--model", args->model, "Motion model JSON file or built-in name (locobot, ideal)")->capture_default_str();
    if (logs) c->add_option("--log", args->logs, "Measurement log CSV files")->required()->expected(1, -1);
    c->add_flag("--skip-bad", args->skip_bad, "Skip and count bad rows instead of failing");
  };
  auto* cmp = calib->add_subcommand("compare", "How a model (as given) explains the logs");
  common(cmp, true);
  cmp->add_option("--report", args->report, "Write DIR/compare.json and DIR/report.html");
  cmp->callback([args] { run_compare(*args); });

  auto* dia = calib->add_subcommand("diagnose", "Fit every candidate effect on train logs, score on held-out logs");
  common(dia, true);
  dia->add_option("--heldout", args->heldout, "Held-out measurement logs (whole episodes)")->required()->expected(1, -1);
  dia->add_option("--report", args->report, "Output folder: diagnosis.json, report.html, fitted_model.json")->required();
  dia->add_option("--max-effects", args->max_effects, "Length of the greedy model ladder")->capture_default_str()->check(CLI::Range(0, 10));
  dia->add_option("--threads", args->threads, "Threads for the candidates")->capture_default_str()->check(CLI::Range(1, 64));
  dia->add_flag("--exact-base", args->exact_base,
                "Take a refitted base (fitted_on_steps in its file) as exact: no allowance for its own sampling error");
  dia->callback([args] { run_diagnose(*args); });

  auto* fit = calib->add_subcommand("fit", "Fit added effects' parameters and write a model file");
  common(fit, true);
  fit->add_option("--add", args->adds, "Effect spec: inline JSON or @file (a diagnose candidate's spec)");
  fit->add_option("--out", args->out, "Output model JSON")->required();
  fit->add_flag("--refit-base", args->refit_base,
                "Refit the base mixtures from these logs (components per action chosen by held-out likelihood)");
  fit->add_option("--max-components", args->max_components, "With --refit-base: at most this many per mixture")
      ->capture_default_str()->check(CLI::Range(1, 8));
  fit->callback([args] { run_fit(*args); });

  auto* sim = calib->add_subcommand("simulate", "Replay a log's actions and covariates through a model");
  common(sim, false);
  sim->add_option("--like", args->like, "Log whose actions, covariates, times and start poses to replay")->required();
  sim->add_option("--out", args->out, "Output CSV")->required();
  sim->add_option("--seed", args->seed, "Random seed")->capture_default_str();
  sim->callback([args] { run_simulate(*args); });
}

}  // namespace ans::cli
