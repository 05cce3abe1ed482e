#include "calib/report.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/text.h"

namespace ans::calib {

namespace {

const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"};


std::string num(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

struct Series {
  std::string name;
  std::vector<double> x, y;
  bool dashed = false;
};

// A line plot with axes; log scales when asked (non-positive values are dropped there).
std::string plot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                 const std::vector<Series>& series, bool logx, bool logy, const std::vector<std::string>& xticks = {},
                 bool equal_aspect = false, bool zero_line = false) {
  const double W = 520, H = 300, L = 60, R = 150, T = 28, B = 46;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  const auto tx = [&](double v) { return logx ? std::log10(v) : v; };
  const auto ty = [&](double v) { return logy ? std::log10(v) : v; };
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      if ((logx && s.x[i] <= 0) || (logy && s.y[i] <= 0) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, tx(s.x[i])), x1 = std::max(x1, tx(s.x[i]));
      y0 = std::min(y0, ty(s.y[i])), y1 = std::max(y1, ty(s.y[i]));
    }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (zero_line) y0 = std::min(y0, 0.0), y1 = std::max(y1, 0.0);
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pw = W - L - R, ph = H - T - B;
  if (equal_aspect) {
    const double sx = (x1 - x0) / pw, sy = (y1 - y0) / ph, s = std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * pw, x1 = cx + 0.5 * s * pw, y0 = cy - 0.5 * s * ph, y1 = cy + 0.5 * s * ph;
  }
  const auto px = [&](double v) { return L + (tx(v) - x0) / (x1 - x0) * pw; };
  const auto py = [&](double v) { return T + ph - (ty(v) - y0) / (y1 - y0) * ph; };
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' viewBox='0 0 " << W << " " << H
    << "' style='background:#fff;border:1px solid #ddd;margin:4px'>";
  o << "<text x='" << L << "' y='18' font-size='13' font-weight='bold'>" << html_escape(title) << "</text>";
  o << "<rect x='" << L << "' y='" << T << "' width='" << pw << "' height='" << ph << "' fill='none' stroke='#888'/>";
  for (int k = 0; k <= 4; ++k) {
    const double yv = y0 + (y1 - y0) * k / 4, yp = T + ph - ph * k / 4;
    o << "<line x1='" << L << "' x2='" << L + pw << "' y1='" << yp << "' y2='" << yp << "' stroke='#eee'/>";
    o << "<text x='" << L - 4 << "' y='" << yp + 4 << "' font-size='10' text-anchor='end'>"
      << num(logy ? std::pow(10.0, yv) : yv, 3) << "</text>";
    if (xticks.empty()) {
      const double xv = x0 + (x1 - x0) * k / 4, xp = L + pw * k / 4;
      o << "<text x='" << xp << "' y='" << T + ph + 14 << "' font-size='10' text-anchor='middle'>"
        << num(logx ? std::pow(10.0, xv) : xv, 3) << "</text>";
    }
  }
  for (size_t k = 0; k < xticks.size(); ++k)
    o << "<text x='" << px(static_cast<double>(k)) << "' y='" << T + ph + 14 << "' font-size='9' text-anchor='middle'>"
      << html_escape(xticks[k].substr(0, 14)) << "</text>";
  if (zero_line) o << "<line x1='" << L << "' x2='" << L + pw << "' y1='" << py(0) << "' y2='" << py(0) << "' stroke='#444' stroke-dasharray='2,2'/>";
  o << "<text x='" << L + pw / 2 << "' y='" << H - 8 << "' font-size='11' text-anchor='middle'>" << html_escape(xlabel) << "</text>";
  o << "<text x='12' y='" << T + ph / 2 << "' font-size='11' text-anchor='middle' transform='rotate(-90 12 " << T + ph / 2
    << ")'>" << html_escape(ylabel) << "</text>";
  for (size_t si = 0; si < series.size(); ++si) {
    const auto& s = series[si];
    const char* col = kColors[si % 7];
    o << "<polyline fill='none' stroke='" << col << "' stroke-width='1.6'" << (s.dashed ? " stroke-dasharray='5,3'" : "")
      << " points='";
    for (size_t i = 0; i < s.x.size(); ++i) {
      if ((logx && s.x[i] <= 0) || (logy && s.y[i] <= 0) || !std::isfinite(s.y[i])) continue;
      o << px(s.x[i]) << "," << py(s.y[i]) << " ";
    }
    o << "'/>";
    if (s.x.size() < 40)
      for (size_t i = 0; i < s.x.size(); ++i)
        if (!((logx && s.x[i] <= 0) || (logy && s.y[i] <= 0) || !std::isfinite(s.y[i])))
          o << "<circle cx='" << px(s.x[i]) << "' cy='" << py(s.y[i]) << "' r='2.5' fill='" << col << "'/>";
    o << "<line x1='" << L + pw + 8 << "' x2='" << L + pw + 24 << "' y1='" << T + 10 + 14 * si << "' y2='" << T + 10 + 14 * si
      << "' stroke='" << col << "' stroke-width='2'" << (s.dashed ? " stroke-dasharray='4,2'" : "") << "/>";
    o << "<text x='" << L + pw + 28 << "' y='" << T + 14 + 14 * si << "' font-size='10'>" << html_escape(s.name.substr(0, 22)) << "</text>";
  }
  o << "</svg>";
  return o.str();
}

void residual_plots(std::ostringstream& o, const nlohmann::json& cmp) {
  const auto& tables = cmp.at("residual_z_by_covariate");
  const char* actions[] = {"forward", "turn_left", "turn_right"};
  const int primary[] = {0, 2, 2};
  for (auto it = tables.begin(); it != tables.end(); ++it) {
    std::vector<std::string> bins;
    std::vector<Series> series;
    for (int a = 0; a < 3; ++a)
      for (int odo = 0; odo < 2; ++odo)
        series.push_back({std::string(actions[a]) + (odo ? " odometry" : " actuation") + (primary[a] ? " theta" : " x"), {}, {}, odo == 1});
    int k = 0;
    for (auto b = it.value().begin(); b != it.value().end(); ++b, ++k) {
      bins.push_back(b.key());
      for (int a = 0; a < 3; ++a) {
        if (!b.value().contains(actions[a])) continue;
        for (int odo = 0; odo < 2; ++odo) {
          const auto& z = b.value()[actions[a]][odo ? "odometry_z" : "actuation_z"];
          series[static_cast<size_t>(a * 2 + odo)].x.push_back(k);
          series[static_cast<size_t>(a * 2 + odo)].y.push_back(z["mean"][primary[a]].get<double>());
        }
      }
    }
    o << plot("residual vs " + it.key(), it.key(), "mean residual / model sd", series, false, false, bins, false, true);
  }
}

// Why the channel: the same change fitted in each channel, and the residual signature per level (an unseen change
// moves the actuation and the odometry error with opposite signs, a seen one the actuation only, a sensor one the
// odometry only).
void signature_section(std::ostringstream& o, const nlohmann::json& ev) {
  o << "<h2>Why this channel: " << html_escape(ev["effect"].get<std::string>()) << "</h2><p>"
    << html_escape(ev["summary"].get<std::string>()) << "</p>";
  if (ev.contains("switched_from"))
    o << "<p>The best-scoring candidate was " << html_escape(ev["switched_from"].get<std::string>())
      << "; the same change explains more in the channel above.</p>";
  const auto& g = ev["train_delta_log_likelihood"];
  o << "<table><tr><th>channel</th><th>train log-likelihood gain of the same change</th></tr>";
  for (const char* ch : {"seen", "unseen", "odometry"})
    o << "<tr><td>" << ch << "</td><td>" << num(g[ch].get<double>(), 6) << "</td></tr>";
  o << "</table>";
  const std::string comp = ev["component"].get<std::string>();
  const bool angle = comp == "theta";
  const double unit = angle ? 180.0 / 3.14159265358979323846 : 1000.0;
  Series act{"actuation residual", {}, {}, false}, odo{"odometry-error residual", {}, {}, true};
  std::vector<std::string> ticks;
  int k = 0;
  for (const auto& l : ev["levels"]) {
    if (l["steps"].get<int>() == 0) continue;
    ticks.push_back(l["level"].get<std::string>());
    act.x.push_back(k), odo.x.push_back(k);
    act.y.push_back(l["actuation_residual"].get<double>() * unit);
    odo.y.push_back(l["odometry_residual"].get<double>() * unit);
    ++k;
  }
  if (!ticks.empty())
    o << plot("residual signature per level (" + comp + ")", "level", std::string("mean residual (") + (angle ? "deg" : "mm") + ")",
              {act, odo}, false, false, ticks, false, true);
}

}  // namespace

std::string report_html(const ReportInput& in) {
  std::ostringstream o;
  o << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>" << html_escape(in.title) << "</title><style>"
    << "body{font-family:sans-serif;margin:20px;color:#222;background:#fafafa}table{border-collapse:collapse;margin:8px 0}"
    << "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px}th{background:#eee}.good{color:#070}.bad{color:#a00}"
    << "</style></head><body>";
  o << "<h1>" << html_escape(in.title) << "</h1><p><b>" << html_escape(in.summary) << "</b></p>";
  for (const auto& n : in.notes) o << "<p>" << html_escape(n) << "</p>";
  if (in.diagnosis) {
    const auto& d = *in.diagnosis;
    o << "<h2>Model ladder</h2><table><tr><th>model</th><th>held-out NLL / step</th><th>train NLL / step</th>"
      << "<th>delta BIC</th><th>held-out drift at 50 steps (m)</th></tr>";
    for (const auto& r : d["ladder"])
      o << "<tr><td>" << (r["added"].is_null() ? std::string("given model") : "+ " + html_escape(r["added"].get<std::string>()))
        << "</td><td>" << num(r["heldout_nll_per_step"].get<double>(), 6) << "</td><td>"
        << num(r["train_nll_per_step"].get<double>(), 6) << "</td><td>" << num(r["delta_bic"].get<double>(), 5) << "</td><td>"
        << num(r["heldout_drift_50_steps_m"].get<double>(), 4) << "</td></tr>";
    o << "</table><h2>Candidates (best first)</h2><table><tr><th>#</th><th>effect</th><th>delta BIC</th>"
      << "<th>held-out delta NLL / step</th><th>params</th><th>significant</th><th>explanation</th></tr>";
    int k = 0;
    for (const auto& c : d["candidates"]) {
      if (++k > 12) break;
      o << "<tr><td>" << k << "</td><td>" << html_escape(c["label"].get<std::string>()) << "</td><td>" << num(c["delta_bic"].get<double>(), 5)
        << "</td><td>" << num(c["heldout_delta_nll_per_step"].get<double>(), 4) << "</td><td>" << c["num_params"].get<int>()
        << "</td><td class='" << (c["significant"].get<bool>() ? "good'>yes" : "bad'>no") << "</td><td>"
        << html_escape(c["explanation"].get<std::string>()) << "</td></tr>";
    }
    o << "</table>";
    if (d.contains("channel_evidence")) signature_section(o, d["channel_evidence"]);
  }
  if (in.compare) {
    const auto& c = *in.compare;
    o << "<h2>How the model explains the steps</h2><table><tr><th></th><th>actuation</th><th>odometry</th><th>total</th></tr>"
      << "<tr><td>NLL per step (given model)</td><td>" << num(c["nll_per_step"]["actuation"].get<double>(), 6) << "</td><td>"
      << num(c["nll_per_step"]["odometry"].get<double>(), 6) << "</td><td>" << num(c["nll_per_step"]["total"].get<double>(), 6) << "</td></tr>";
    if (in.compare_fitted) {
      const auto& f = *in.compare_fitted;
      o << "<tr><td>NLL per step (fitted model)</td><td>" << num(f["nll_per_step"]["actuation"].get<double>(), 6) << "</td><td>"
        << num(f["nll_per_step"]["odometry"].get<double>(), 6) << "</td><td>" << num(f["nll_per_step"]["total"].get<double>(), 6) << "</td></tr>";
    }
    o << "</table><table><tr><th>action</th><th>steps</th><th>actuation mean error (x m, y m, theta rad)</th>"
      << "<th>actuation RMSE</th><th>odometry mean error</th><th>inside 1 / 2 sigma (act; expected 0.20 / 0.74)</th></tr>";
    for (auto it = c["per_action"].begin(); it != c["per_action"].end(); ++it) {
      const auto& a = it.value();
      const auto vec = [](const nlohmann::json& v) {
        return num(v[0].get<double>(), 3) + ", " + num(v[1].get<double>(), 3) + ", " + num(v[2].get<double>(), 3);
      };
      o << "<tr><td>" << it.key() << "</td><td>" << a["actuation_residual"]["count"].get<double>() << "</td><td>"
        << vec(a["actuation_residual"]["mean"]) << "</td><td>" << vec(a["actuation_residual"]["rmse"]) << "</td><td>"
        << vec(a["odometry_residual"]["mean"]) << "</td><td>" << num(a["calibration"]["actuation_inside_1sigma"].get<double>(), 3)
        << " / " << num(a["calibration"]["actuation_inside_2sigma"].get<double>(), 3) << "</td></tr>";
    }
    o << "</table><h2>Error growth (open loop, log-log)</h2>";
    std::vector<Series> g;
    const auto add_growth = [&](const nlohmann::json& cm, const std::string& name) {
      Series s{name + ": model mean vs truth", {}, {}, false}, od{"odometry vs truth", {}, {}, true};
      for (const auto& r : cm["open_loop_drift"]) {
        s.x.push_back(r["steps"].get<double>());
        s.y.push_back(r["model_translation_rms_m"].get<double>());
        od.x.push_back(r["steps"].get<double>());
        od.y.push_back(r["odometry_translation_rms_m"].get<double>());
      }
      g.push_back(s);
      return od;
    };
    const Series od = add_growth(c, "given");
    if (in.compare_fitted) add_growth(*in.compare_fitted, "fitted");
    g.push_back(od);
    o << plot("translation error vs segment length", "steps", "RMS translation error (m)", g, true, true);
    o << "<h2>Residuals against each covariate (given model)</h2>";
    residual_plots(o, c);
  }
  if (!in.trajectories.empty()) {
    o << "<h2>Measured vs simulated trajectories</h2>";
    std::vector<Series> s;
    for (const auto& t : in.trajectories) {
      Series x{t.name, {}, {}, s.size() > 0};
      for (const auto& p : t.poses) x.x.push_back(p.x), x.y.push_back(p.y);
      s.push_back(x);
    }
    o << plot("trajectory (world x-y, m)", "x (m)", "y (m)", s, false, false, {}, true);
  }
  o << "</body></html>\n";
  return o.str();
}

}  // namespace ans::calib
