#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "common/text.h"

#include "common/error.h"
#include "common/files.h"
#include "server/nav/fast_marching.h"

namespace ans::eval {

namespace fs = std::filesystem;

EpisodeMetrics episode_metrics(const policies::EpisodeRecord& r, const sim::SceneModel& scene,
                               const std::string& size_class, bool pointgoal, std::optional<double> geodesic_start,
                               const MetricsOptions& options) {
  EpisodeMetrics m;
  m.episode_id = r.episode_id;
  m.scene_id = r.scene_id;
  m.size_class = size_class;
  m.steps = r.steps;
  m.collisions = r.collisions;
  m.explorable_m2 = r.explorable_m2;
  m.cov_m2 = r.covered_m2();
  m.pct_cov = r.coverage_ratio();
  m.path_length_m = r.path_length_m;
  m.stopped = r.stopped;
  m.attempts = r.attempts;
  m.left_map = r.left_map;
  m.pointgoal = pointgoal && r.goal.has_value();
  if (!m.pointgoal || r.true_trajectory.empty()) return m;
  const nav::SceneMaps& maps = scene.maps();
  nav::FastMarching ws;
  const Pose2& last = r.true_trajectory.back();
  const Pose2& first = r.true_trajectory.front();
  m.final_geodesic_m = nav::geodesic_distance(ws, maps.spec, maps.navigable.data, {last.x, last.y}, *r.goal);
  m.start_geodesic_m = geodesic_start ? *geodesic_start
                                      : nav::geodesic_distance(ws, maps.spec, maps.navigable.data,
                                                               {first.x, first.y}, *r.goal);
  m.success = r.stopped && m.final_geodesic_m <= options.success_m;
  if (m.success && std::isfinite(m.start_geodesic_m))
    m.spl = m.start_geodesic_m / std::max(m.path_length_m, m.start_geodesic_m);
  return m;
}

nlohmann::json to_json(const EpisodeMetrics& m) {
  nlohmann::json j = {{"episode_id", m.episode_id}, {"scene_id", m.scene_id},     {"size_class", m.size_class},
                      {"steps", m.steps},           {"collisions", m.collisions}, {"explorable_m2", m.explorable_m2},
                      {"cov_m2", m.cov_m2},         {"pct_cov", m.pct_cov},       {"path_length_m", m.path_length_m}};
  if (m.attempts > 1) j["attempts"] = m.attempts;  // run again after its server was lost
  if (m.left_map) j["left_map"] = true;
  if (m.pointgoal) {
    j["stopped"] = m.stopped;
    j["success"] = m.success;
    j["spl"] = m.spl;
    j["final_geodesic_m"] = std::isfinite(m.final_geodesic_m) ? nlohmann::json(m.final_geodesic_m) : nullptr;
    j["start_geodesic_m"] = m.start_geodesic_m;
  }
  if (!m.picture.empty()) j["picture"] = "maps/" + m.picture;
  return j;
}

namespace {
struct Sums {
  int n = 0, goals = 0;
  double cov = 0, pct = 0, succ = 0, spl = 0;
  void add(const EpisodeMetrics& m) {
    ++n, cov += m.cov_m2, pct += m.pct_cov;
    if (m.pointgoal) ++goals, succ += m.success ? 1.0 : 0.0, spl += m.spl;
  }
  nlohmann::json json() const {
    nlohmann::json j = {{"episodes", n}, {"cov_m2", n ? cov / n : 0.0}, {"pct_cov", n ? pct / n : 0.0}};
    if (goals > 0) j["succ"] = succ / goals, j["spl"] = spl / goals, j["pointgoal_episodes"] = goals;
    return j;
  }
};


std::string num(const nlohmann::json& v, int digits = 3) {
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (!v.is_number()) return v.is_null() ? "-" : html_escape(v.dump());
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v.get<double>());
  return b;
}
}  // namespace

nlohmann::json summarize(const std::vector<EpisodeMetrics>& episodes) {
  Sums all;
  std::map<std::string, Sums> per;
  for (const auto& m : episodes) all.add(m), per[m.size_class].add(m);
  nlohmann::json j = {{"overall", all.json()}, {"per_size_class", nlohmann::json::object()}};
  for (const auto& [cls, s] : per) j["per_size_class"][cls] = s.json();
  return j;
}


void write_html_report(const fs::path& dir, const ReportInfo& info, const nlohmann::json& summary,
                       const std::vector<EpisodeMetrics>& episodes) {
  std::ostringstream h;
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(info.title) << "</title>\n"
    << "<style>body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}"
       ".pics{display:flex;flex-wrap:wrap;gap:1em}.pics figure{margin:0}.pics img{max-width:420px}</style>\n"
    << "</head><body>\n<h1>" << html_escape(info.title) << "</h1>\n<table>";
  for (const auto& [k, v] : info.run.items())
    h << "<tr><th class=l>" << html_escape(k) << "</th><td class=l>" << (v.is_string() ? html_escape(v.get<std::string>()) : num(v))
      << "</td></tr>";
  h << "</table>\n<h2>Summary</h2>\n<table><tr><th class=l>episodes</th><th>n</th><th>Cov (m2)</th><th>%Cov</th>"
       "<th>Succ</th><th>SPL</th></tr>\n";
  auto row = [&](const std::string& name, const nlohmann::json& s) {
    h << "<tr><td class=l>" << html_escape(name) << "</td><td>" << num(s["episodes"]) << "</td><td>" << num(s["cov_m2"], 2)
      << "</td><td>" << num(s["pct_cov"]) << "</td><td>" << (s.contains("succ") ? num(s["succ"]) : "-")
      << "</td><td>" << (s.contains("spl") ? num(s["spl"]) : "-") << "</td></tr>\n";
  };
  row("all", summary["overall"]);
  for (const auto& [cls, s] : summary["per_size_class"].items()) row(cls, s);
  h << "</table>\n<h2>Episodes</h2>\n<table><tr><th class=l>episode</th><th class=l>size</th><th>steps</th>"
       "<th>collisions</th><th>explorable (m2)</th><th>Cov (m2)</th><th>%Cov</th><th>path (m)</th><th>Succ</th>"
       "<th>SPL</th></tr>\n";
  for (const auto& m : episodes) {
    h << "<tr><td class=l>" << html_escape(m.episode_id)
      << (m.attempts > 1 ? " (retried: run " + std::to_string(m.attempts) + ")" : std::string())
      << (m.left_map ? " (ended at the map's edge)" : "")
      << "</td><td class=l>" << html_escape(m.size_class) << "</td><td>"
      << m.steps << "</td><td>" << m.collisions << "</td><td>" << num(m.explorable_m2, 2) << "</td><td>"
      << num(m.cov_m2, 2) << "</td><td>" << num(m.pct_cov) << "</td><td>" << num(m.path_length_m, 2) << "</td><td>"
      << (m.pointgoal ? (m.success ? "yes" : "no") : "-") << "</td><td>" << (m.pointgoal ? num(m.spl) : "-")
      << "</td></tr>\n";
  }
  h << "</table>\n<h2>Maps</h2>\n<p>Ground-truth obstacles grey, explored light blue, predicted obstacles green, true "
       "trajectory dark red, pose estimate light red, long-term goals blue.</p>\n<div class=pics>\n";
  for (const auto& m : episodes) {
    if (m.picture.empty()) continue;
    std::ifstream f(dir / "maps" / m.picture, std::ios::binary);
    if (!f) continue;
    std::ostringstream bytes;
    bytes << f.rdbuf();
    h << "<figure><img alt=\"" << html_escape(m.episode_id) << "\" src=\"data:image/png;base64," << base64(bytes.str())
      << "\"><figcaption>" << html_escape(m.episode_id) << ": %Cov " << num(m.pct_cov) << "</figcaption></figure>\n";
  }
  h << "</div>\n</body></html>\n";
  write_text_file(dir / "index.html", h.str());
}

}  // namespace ans::eval
