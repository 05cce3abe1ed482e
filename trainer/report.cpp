#include "trainer/report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"
#include "common/text.h"

namespace ans::trainer {

CsvLog::CsvLog(const std::filesystem::path& path) : path_(path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  if (std::filesystem::exists(path)) {
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    std::stringstream ss(header);
    for (std::string c; std::getline(ss, c, ',');) {
      if (c != "step") columns_.push_back(c);
    }
  }
  out_.open(path, std::ios::app);
  require(out_.good(), "metrics '" + path.string() + "': cannot open for writing");
}

void CsvLog::write(int64_t step, const std::vector<std::pair<std::string, double>>& values) {
  if (columns_.empty()) {
    out_ << "step";
    for (const auto& [k, v] : values) columns_.push_back(k), out_ << ',' << k;
    out_ << '\n';
  }
  std::map<std::string, double> by(values.begin(), values.end());
  out_ << step;
  for (const auto& c : columns_) {
    out_ << ',';
    const auto it = by.find(c);
    if (it != by.end() && std::isfinite(it->second)) out_ << it->second;
  }
  out_ << '\n';
  out_.flush();
  require(out_.good(), "metrics '" + path_.string() + "': write failed");
}

namespace {

struct Series {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, y)
};

// One SVG line plot of several series against the record's wall time (minutes).
std::string plot(const std::string& title, const std::vector<Series>& series) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series)
    for (const auto& [x, y] : s.points) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  std::ostringstream o;
  o << "<div class=plot><h3>" << html_escape(title) << "</h3>";
  if (x0 > x1) {
    o << "<p>(no data)</p></div>";
    return o.str();
  }
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y1 = y0 + 1, y0 -= 1;
  const double W = 520, H = 220, L = 60, B = 30, T = 10, R = 10;
  auto px = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double y) { return T + (1 - (y - y0) / (y1 - y0)) * (H - T - B); };
  static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  o << "<svg width=" << W << " height=" << H << " xmlns='http://www.w3.org/2000/svg'>";
  o << "<rect x=" << L << " y=" << T << " width=" << (W - L - R) << " height=" << (H - T - B)
    << " fill=none stroke='#999'/>";
  o.precision(4);
  o << "<text x=2 y=" << (T + 10) << " font-size=11>" << y1 << "</text><text x=2 y=" << (H - B) << " font-size=11>"
    << y0 << "</text><text x=" << L << " y=" << (H - 8) << " font-size=11>" << x0 << " min</text><text x="
    << (W - R - 60) << " y=" << (H - 8) << " font-size=11>" << x1 << " min</text>";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const char* c = colors[i % 6];
    o << "<polyline fill=none stroke='" << c << "' stroke-width=1.5 points='";
    for (const auto& [x, y] : series[i].points) o << px(x) << ',' << py(y) << ' ';
    o << "'/><text x=" << (L + 8) << " y=" << (T + 14 + 13 * i) << " font-size=11 fill='" << c << "'>"
      << html_escape(series[i].name) << "</text>";
  }
  o << "</svg></div>";
  return o.str();
}

std::string fixed(const nlohmann::json& v, int digits) {
  if (!v.is_number()) return "-";
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v.get<double>();
  return o.str();
}

// The comparison of `ans eval` reports: one row per eval (overall and per size class), then one row per episode
// with every eval's Cov side by side (episodes matched by id, so the evals should share episodes and seed).
std::string eval_tables(const std::filesystem::path& run_dir, const std::vector<EvalLink>& evals) {
  std::vector<nlohmann::json> m;
  for (const auto& e : evals) {
    const auto file = e.dir / "metrics.json";
    std::ifstream in(file);
    require(in.good(), "trainer report: eval '" + e.name + "': no '" + file.string() + "'");
    try {
      m.push_back(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception& x) {
      throw Error("trainer report: eval '" + e.name + "': '" + file.string() + "' is not JSON (" + x.what() + ")");
    }
    require(m.back().contains("overall") && m.back().contains("episodes"),
            "trainer report: eval '" + e.name + "': '" + file.string() + "' has no overall / episodes");
  }
  std::ostringstream h;
  h << "<h2>Evaluation</h2><table><tr><td>eval</td><td>policy</td><td>episodes</td><td>steps</td><td>Cov (m2)</td>"
       "<td>%Cov</td>";
  std::vector<std::string> classes;
  for (const auto& j : m) {
    const nlohmann::json per = j.value("per_size_class", nlohmann::json::object());  // items() must not outlive it
    for (const auto& [cls, v] : per.items())
      if (std::find(classes.begin(), classes.end(), cls) == classes.end()) classes.push_back(cls);
  }
  for (const auto& c : classes) h << "<td>%Cov " << html_escape(c) << "</td>";
  h << "</tr>";
  for (std::size_t i = 0; i < evals.size(); ++i) {
    std::error_code ec;
    auto link = std::filesystem::relative(evals[i].dir / "index.html", run_dir, ec);
    if (ec || link.empty()) link = std::filesystem::absolute(evals[i].dir / "index.html");
    const auto& run = m[i].value("run", nlohmann::json::object());
    const auto& o = m[i]["overall"];
    h << "<tr><td><a href='" << html_escape(link.string()) << "'>" << html_escape(evals[i].name) << "</a></td><td>"
      << html_escape(run.value("policy", std::string("?")))
      << (run.contains("learned") ? " (" + html_escape(run["learned"].value("arch", std::string())) + ")" : "")
      << "</td><td>" << m[i]["episodes"].size() << "</td><td>" << run.value("steps", 0) << "</td><td>"
      << fixed(o.value("cov_m2", nlohmann::json()), 2) << "</td><td>" << fixed(o.value("pct_cov", nlohmann::json()), 3)
      << "</td>";
    for (const auto& c : classes) {
      const auto& per = m[i].value("per_size_class", nlohmann::json::object());
      h << "<td>" << (per.contains(c) ? fixed(per[c].value("pct_cov", nlohmann::json()), 3) : "-") << "</td>";
    }
    h << "</tr>";
  }
  h << "</table><h3>Per episode: Cov (m2) / %Cov</h3><table><tr><td>episode</td><td>scene</td>";
  for (const auto& e : evals) h << "<td>" << html_escape(e.name) << "</td>";
  h << "</tr>";
  std::vector<std::string> ids;  // first eval's order, then any others
  std::map<std::string, std::vector<const nlohmann::json*>> by_id;
  for (std::size_t i = 0; i < m.size(); ++i)
    for (const auto& ep : m[i]["episodes"]) {
      const std::string id = ep.value("episode_id", std::string());
      auto& row = by_id[id];
      if (row.empty()) row.resize(m.size(), nullptr), ids.push_back(id);
      row[i] = &ep;
    }
  for (const auto& id : ids) {
    const auto& row = by_id[id];
    const nlohmann::json* any = *std::find_if(row.begin(), row.end(), [](auto* p) { return p != nullptr; });
    h << "<tr><td>" << html_escape(id) << "</td><td>" << html_escape(any->value("scene_id", std::string())) << "</td>";
    for (const auto* ep : row)
      h << "<td>" << (ep ? fixed(ep->value("cov_m2", nlohmann::json()), 2) + " / " +
                               fixed(ep->value("pct_cov", nlohmann::json()), 3)
                         : "-")
        << "</td>";
    h << "</tr>";
  }
  h << "</table>";
  return h.str();
}

}  // namespace

EvalLink parse_eval_link(const std::string& text) {
  const auto eq = text.find('=');
  require(eq != std::string::npos && eq > 0 && eq + 1 < text.size(),
          "trainer report: --eval '" + text + "' is not NAME=DIR");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::filesystem::path write_html_report(const std::filesystem::path& run_dir, const std::vector<EvalLink>& evals) {
  const auto log = run_dir / "metrics.jsonl";
  std::ifstream in(log);
  require(in.good(), "trainer report: no metrics log '" + log.string() + "'");
  std::map<std::string, Series> all;
  nlohmann::json last = nlohmann::json::object();  // per metric, its newest value (records carry what changed)
  int records = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      continue;  // a line cut by a crash
    }
    if (!j.contains("wall_s")) continue;
    const double x = j["wall_s"].get<double>() / 60.0;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!it.value().is_number()) continue;
      Series& s = all[it.key()];
      s.name = it.key();
      s.points.emplace_back(x, it.value().get<double>());
    }
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!it.value().is_null()) last[it.key()] = it.value();
    ++records;
  }
  auto pick = [&](std::initializer_list<const char*> names) {
    std::vector<Series> v;
    for (const char* n : names)
      if (auto it = all.find(n); it != all.end()) v.push_back(it->second);
    return v;
  };
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=utf-8><title>ans trainer: " << html_escape(run_dir.filename().string())
    << "</title><style>body{font-family:sans-serif;margin:20px} .plot{display:inline-block;margin:8px}"
       " table{border-collapse:collapse} td{border:1px solid #ccc;padding:2px 8px}</style></head><body>";
  h << "<h1>ans trainer run " << html_escape(run_dir.string()) << "</h1><p>" << records << " records</p>";
  // The comparison first: what a user reads the report for.
  if (!evals.empty()) h << eval_tables(run_dir, evals);
  h << "<h2>Plots</h2>";
  h << plot("SLAM loss (train, held-out)", pick({"slam_loss", "heldout_slam_loss"}));
  h << plot("SLAM pose loss (MSE of the correction)", pick({"slam_pose_loss", "heldout_pose_loss", "heldout_pose_loss_odometry"}));
  h << plot("Held-out maps vs ground truth", pick({"obstacle_iou", "obstacle_f1", "explored_iou", "explored_f1"}));
  h << plot("Held-out obstacle cells: share in the truth and in the prediction",
            pick({"obstacle_truth_share", "obstacle_pred_share"}));
  h << plot("Pose error at episode end (m)", pick({"episode_pose_error_m", "episode_odometry_error_m"}));
  h << plot("Coverage per episode (m2)", pick({"episode_covered_m2"}));
  h << plot("Local policy (imitation)", pick({"local_loss", "local_accuracy"}));
  h << plot("Global policy (PPO)", pick({"ppo_value_loss", "ppo_action_loss", "ppo_mean_return"}));
  h << plot("Frames/s received and trained", pick({"frames_received_per_s", "frames_trained_per_s"}));
  h << plot("SLAM updates per env step (achieved vs target)", pick({"slam_ratio", "slam_ratio_target"}));
  h << plot("Share of trainer wall time in network math", pick({"network_share"}));
  if (!last.empty()) {
    // Below the comparison and the curves; numbers to 4 significant digits.
    h << "<h2>Latest value of each metric</h2><table>";
    for (auto it = last.begin(); it != last.end(); ++it) {
      std::string v = it.value().dump();
      if (it.value().is_number_float()) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.4g", it.value().get<double>());
        v = buf;
      }
      h << "<tr><td>" << html_escape(it.key()) << "</td><td>" << html_escape(v) << "</td></tr>";
    }
    h << "</table>";
  }
  h << "</body></html>\n";
  const auto out = run_dir / "report.html";
  std::ofstream f(out);
  f << h.str();
  require(f.good(), "trainer report: cannot write '" + out.string() + "'");
  return out;
}

}  // namespace ans::trainer
