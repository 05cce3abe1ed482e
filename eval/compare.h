#pragma once
// Comparing runs on the same episodes (the paper's Table 2 and Figure 3): results folders of `ans explore`
// (summary.json, coverage_curve.csv) or `ans eval` (metrics.json) -> Cov / %Cov means with 95% intervals,
// overall and per size class, and %Cov against steps. Plain C++ (no LibTorch).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace ans::eval {

struct Interval {
  double mean = 0.0, half_width = 0.0;  // mean +- half_width: 1.96 standard errors (normal approximation)
  int n = 0;
};
Interval mean_interval(const std::vector<double>& values);

struct RunResults {
  std::string name;
  std::filesystem::path dir;
  std::map<std::string, std::vector<double>> pct_cov, cov_m2;  // "all" and each size class -> per episode
  std::vector<int> curve_steps;                                // steps of the mean coverage curve
  std::vector<double> curve_pct_cov;                           // mean %Cov over episodes at those steps
};

// Reads DIR/summary.json (explore) or DIR/metrics.json (eval); throws ans::Error naming the file when neither
// exists or it lacks per-episode rows.
RunResults read_results(const std::string& name, const std::filesystem::path& dir);

// A Markdown table (one row per run: Cov and %Cov overall, %Cov per size class, mean [95% interval]) and a
// self-contained HTML page with the same table and the %Cov-vs-steps curves as inline SVG.
std::string results_markdown(const std::vector<RunResults>& runs);
std::string results_html(const std::vector<RunResults>& runs, const std::string& title);

}  // namespace ans::eval
