#include "eval/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/files.h"
#include "common/text.h"

namespace ans::eval {
namespace fs = std::filesystem;

Interval mean_interval(const std::vector<double>& v) {
  Interval r;
  r.n = static_cast<int>(v.size());
  if (v.empty()) return r;
  double s = 0.0;
  for (double x : v) s += x;
  r.mean = s / r.n;
  if (r.n > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - r.mean) * (x - r.mean);
    r.half_width = 1.96 * std::sqrt(ss / (r.n - 1) / r.n);
  }
  return r;
}

namespace {

// coverage_curve.csv: episode_id,scene_id,size_class,step,cov_m2,pct_cov. Mean %Cov per step over the episodes
// that reached it (every episode of a run has the same length).
void read_curve(RunResults& r) {
  const fs::path file = r.dir / "coverage_curve.csv";
  if (!fs::exists(file)) return;
  std::map<int, std::pair<double, int>> by_step;
  std::istringstream in(read_text_file(file));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (f.size() < 6) throw Error(file.string() + ": a row with fewer than 6 columns: '" + line + "'");
    auto& [sum, n] = by_step[std::stoi(f[3])];
    sum += std::stod(f[5]);
    ++n;
  }
  for (const auto& [step, sn] : by_step) {
    r.curve_steps.push_back(step);
    r.curve_pct_cov.push_back(sn.first / sn.second);
  }
}

std::string cell(const Interval& i, int digits) {
  if (i.n == 0) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f [%.*f, %.*f]", digits, i.mean, digits, i.mean - i.half_width, digits,
                i.mean + i.half_width);
  return buf;
}

std::vector<std::string> size_classes(const std::vector<RunResults>& runs) {
  std::set<std::string> s;
  for (const auto& r : runs)
    for (const auto& [k, v] : r.pct_cov)
      if (k != "all") s.insert(k);
  return {s.begin(), s.end()};
}

}  // namespace

RunResults read_results(const std::string& name, const fs::path& dir) {
  RunResults r;
  r.name = name;
  r.dir = dir;
  fs::path file = dir / "summary.json";
  if (!fs::exists(file)) file = dir / "metrics.json";
  require(fs::exists(file), "results '" + name + "': no summary.json or metrics.json in " + dir.string());
  const nlohmann::json j = read_json_file(file);
  require(j.contains("episodes") && j["episodes"].is_array() && !j["episodes"].empty(),
          file.string() + ": no per-episode rows");
  for (const auto& e : j["episodes"]) {
    require(e.contains("pct_cov") && e.contains("cov_m2"), file.string() + ": an episode without pct_cov / cov_m2");
    const double pct = e["pct_cov"].get<double>(), cov = e["cov_m2"].get<double>();
    const std::string cls = e.value("size_class", std::string("all"));
    r.pct_cov["all"].push_back(pct), r.cov_m2["all"].push_back(cov);
    if (cls != "all") r.pct_cov[cls].push_back(pct), r.cov_m2[cls].push_back(cov);
  }
  read_curve(r);
  return r;
}

std::string results_markdown(const std::vector<RunResults>& runs) {
  const auto classes = size_classes(runs);
  std::ostringstream o;
  o << "| run | episodes | Cov (m2) | %Cov |";
  for (const auto& c : classes) o << " %Cov " << c << " |";
  o << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < classes.size(); ++i) o << "---|";
  o << "\n";
  for (const auto& r : runs) {
    o << "| " << r.name << " | " << r.pct_cov.at("all").size() << " | " << cell(mean_interval(r.cov_m2.at("all")), 2)
      << " | " << cell(mean_interval(r.pct_cov.at("all")), 3) << " |";
    for (const auto& c : classes) {
      const auto it = r.pct_cov.find(c);
      o << " " << (it == r.pct_cov.end() ? std::string("-") : cell(mean_interval(it->second), 3)) << " |";
    }
    o << "\n";
  }
  o << "\nMean [95% interval: mean +- 1.96 standard errors] over the episodes of each run.\n";
  return o.str();
}

std::string results_html(const std::vector<RunResults>& runs, const std::string& title) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"};
  const auto classes = size_classes(runs);
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset='utf-8'><title>" << html_escape(title)
    << "</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}td,th{border:1px "
       "solid #ccc;padding:4px 8px}</style></head><body><h1>"
    << html_escape(title) << "</h1><table><tr><th>run</th><th>episodes</th><th>Cov (m2)</th><th>%Cov</th>";
  for (const auto& c : classes) h << "<th>%Cov " << html_escape(c) << "</th>";
  h << "</tr>";
  for (const auto& r : runs) {
    h << "<tr><td>" << html_escape(r.name) << "</td><td>" << r.pct_cov.at("all").size() << "</td><td>"
      << cell(mean_interval(r.cov_m2.at("all")), 2) << "</td><td>" << cell(mean_interval(r.pct_cov.at("all")), 3)
      << "</td>";
    for (const auto& c : classes) {
      const auto it = r.pct_cov.find(c);
      h << "<td>" << (it == r.pct_cov.end() ? std::string("-") : cell(mean_interval(it->second), 3)) << "</td>";
    }
    h << "</tr>";
  }
  h << "</table><p>Mean [95% interval] over episodes.</p>";
  // %Cov against steps (the paper's Figure 3).
  int max_step = 1;
  for (const auto& r : runs)
    if (!r.curve_steps.empty()) max_step = std::max(max_step, r.curve_steps.back());
  const double W = 640, H = 320, L = 50, B = 30;
  h << "<h2>%Cov against steps</h2><svg width='" << W + 180 << "' height='" << H + B + 10
    << "' xmlns='http://www.w3.org/2000/svg'><rect x='" << L << "' y='0' width='" << W - L << "' height='" << H
    << "' fill='none' stroke='#999'/>";
  for (int k = 0; k <= 4; ++k) {
    const double y = H - H * k / 4.0;
    h << "<text x='" << L - 6 << "' y='" << y + 4 << "' font-size='11' text-anchor='end'>" << k * 0.25 << "</text>";
  }
  h << "<text x='" << W << "' y='" << H + 20 << "' font-size='11' text-anchor='end'>" << max_step
    << " steps</text>";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    if (r.curve_steps.empty()) continue;
    const char* colour = kColours[i % 7];
    h << "<polyline fill='none' stroke='" << colour << "' stroke-width='2' points='";
    for (std::size_t k = 0; k < r.curve_steps.size(); ++k)
      h << L + (W - L) * r.curve_steps[k] / max_step << "," << H - H * std::clamp(r.curve_pct_cov[k], 0.0, 1.0) << " ";
    h << "'/><text x='" << W + 8 << "' y='" << 16 + 16 * i << "' font-size='12' fill='" << colour << "'>"
      << html_escape(r.name) << "</text>";
  }
  h << "</svg></body></html>\n";
  return h.str();
}

}  // namespace ans::eval
