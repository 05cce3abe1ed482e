#pragma once
// The trainer's run outputs besides the JSON-lines log (trainer::MetricsLog): a CSV of the same records and a
// self-contained HTML report with inline SVG plots (no scripts, no external files). Plain C++.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace ans::trainer {

// One row per record; the columns are fixed by the first record (later keys outside them are ignored, missing
// ones left empty). Appends to an existing file without repeating the header.
class CsvLog {
 public:
  explicit CsvLog(const std::filesystem::path& path);
  void write(int64_t step, const std::vector<std::pair<std::string, double>>& values);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::vector<std::string> columns_;
};

// An `ans eval --report DIR` folder (metrics.json, index.html) to compare in the trainer's report, e.g. the trained
// agent and FBE on the same episodes.
struct EvalLink {
  std::string name;
  std::filesystem::path dir;
};
EvalLink parse_eval_link(const std::string& text);  // "NAME=DIR"; throws ans::Error naming the text

// Reads RUN/metrics.jsonl and writes RUN/report.html: one plot per metric group (losses, map IoU/F1, pose error vs
// odometry error, coverage, throughput, network-math share), then, with `evals`, a table comparing their Cov /
// %Cov (overall, per size class, per episode) with links to their own reports. Returns the report's path. Throws
// ans::Error when the log or an eval's metrics.json is missing or unreadable.
std::filesystem::path write_html_report(const std::filesystem::path& run_dir, const std::vector<EvalLink>& evals = {});

}  // namespace ans::trainer
