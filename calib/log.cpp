#include "calib/log.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "common/error.h"
#include "common/files.h"

namespace ans::calib {

namespace {

const char* const kRequired[] = {"episode", "step", "action", "true_x", "true_y", "true_theta",
                                 "odom_x", "odom_y", "odom_theta"};
constexpr int kNumRequired = 9;

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\"");
  const auto e = s.find_last_not_of(" \t\r\"");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) {
      out.push_back(trim(cur));
      cur.clear();
    } else cur += c;
  }
  out.push_back(trim(cur));
  return out;
}

bool parse_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

struct RawFile {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
  std::vector<int> line;
};

}  // namespace

MeasurementLog read_logs(const std::vector<std::string>& paths, bool skip_bad) {
  require(!paths.empty(), "no measurement log given");
  std::vector<RawFile> raws;
  size_t bad_field_rows = 0;
  std::vector<std::string> bad_field_reasons;
  for (const auto& p : paths) {
    RawFile rf;
    rf.path = p;
    std::istringstream in(read_text_or_gz_file(p));  // a gzipped log is read as the CSV it holds
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (trim(line).empty() || line[0] == '#') continue;
      if (rf.header.empty()) {
        rf.header = split(line);
        continue;
      }
      auto c = split(line);
      if (c.size() != rf.header.size()) {
        const std::string why = p + ":" + std::to_string(n) + ": expected " + std::to_string(rf.header.size()) +
                                " fields, got " + std::to_string(c.size());
        if (!skip_bad) throw Error(why);
        ++bad_field_rows;
        if (bad_field_reasons.size() < 20) bad_field_reasons.push_back(why);
        continue;
      }
      rf.cells.push_back(std::move(c));
      rf.line.push_back(n);
    }
    require(!rf.header.empty(), p + ": empty log (no header row)");
    raws.push_back(std::move(rf));
  }
  MeasurementLog log;
  log.files = paths;
  log.skipped_rows = bad_field_rows;
  log.skip_reasons = bad_field_reasons;
  // Column roles; covariates are matched across files by name, numeric when every value parses as a number.
  std::vector<std::string> covs;
  std::map<std::string, bool> numeric_col;
  for (const auto& rf : raws) {
    std::vector<bool> seen(kNumRequired, false);
    for (size_t c = 0; c < rf.header.size(); ++c) {
      const std::string h = lower(rf.header[c]);
      bool req = false;
      for (int k = 0; k < kNumRequired; ++k)
        if (h == kRequired[k]) seen[k] = req = true;
      if (req) continue;
      if (h == "t") { log.has_t = true; continue; }
      if (h == "collided") { log.has_collided = true; continue; }
      require(h != "time" && h != "heading" && h != "previous_action",
              rf.path + ":1: column name '" + rf.header[c] + "' is reserved (use another name)");
      const std::string& name = rf.header[c];
      if (!numeric_col.count(name)) {
        covs.push_back(name);
        numeric_col[name] = true;
      }
      for (const auto& row : rf.cells) {
        double v;
        if (!row[c].empty() && !parse_number(row[c], v)) numeric_col[name] = false;
      }
    }
    for (int k = 0; k < kNumRequired; ++k)
      require(seen[k], rf.path + ":1: missing required column '" + kRequired[k] + "'");
  }
  std::map<std::string, std::pair<bool, int>> cov_index;
  for (const auto& name : covs) {
    if (numeric_col[name]) {
      cov_index[name] = {true, static_cast<int>(log.schema.numeric.size())};
      log.schema.numeric.push_back(name);
    } else {
      cov_index[name] = {false, static_cast<int>(log.schema.categorical.size())};
      log.schema.categorical.push_back({name, {}});
    }
  }
  log.covariate_order = covs;
  const size_t nn = log.schema.numeric.size(), nc = log.schema.categorical.size();
  std::vector<std::map<std::string, int32_t>> dict(nc);

  for (size_t fi = 0; fi < raws.size(); ++fi) {
    const RawFile& rf = raws[fi];
    std::map<std::string, int> col;
    for (size_t c = 0; c < rf.header.size(); ++c) col[lower(rf.header[c])] = static_cast<int>(c);
    std::map<std::string, bool> finished;  // episodes already closed in this file
    std::string cur_name;
    int cur_ep = -1, expect_step = 0, segment = 1;
    const auto close_episode = [&](int line) {
      if (cur_ep < 0) return;
      LogEpisode& ep = log.episodes[static_cast<size_t>(cur_ep)];
      if (ep.num_rows < 2) {
        const std::string why = rf.path + ":" + std::to_string(line) + ": episode '" + ep.name + "' has only one row";
        if (!skip_bad) throw Error(why);
        log.skipped_rows += static_cast<size_t>(ep.num_rows);
        if (log.skip_reasons.size() < 20) log.skip_reasons.push_back(why);
        log.rows.resize(static_cast<size_t>(ep.first_row));
        log.numeric.resize(log.rows.size() * nn);
        log.codes.resize(log.rows.size() * nc);
        log.episodes.pop_back();
      }
      cur_ep = -1;
    };
    for (size_t r = 0; r < rf.cells.size(); ++r) {
      const auto& cells = rf.cells[r];
      const std::string where = rf.path + ":" + std::to_string(rf.line[r]) + ": ";
      try {
        LogRow row;
        const std::string ep_name = cells[static_cast<size_t>(col["episode"])];
        require(!ep_name.empty(), where + "empty episode");
        double step_d = 0.0;
        require(parse_number(cells[static_cast<size_t>(col["step"])], step_d) && step_d >= 0 &&
                    step_d == std::floor(step_d) && step_d <= 2147483647.0,
                where + "step must be a non-negative integer (at most 2^31 - 1)");
        row.step = static_cast<int>(step_d);
        double v[6];
        const char* pose_cols[6] = {"true_x", "true_y", "true_theta", "odom_x", "odom_y", "odom_theta"};
        for (int k = 0; k < 6; ++k)
          require(parse_number(cells[static_cast<size_t>(col[pose_cols[k]])], v[k]) && std::isfinite(v[k]),
                  where + std::string(pose_cols[k]) + " is not a finite number");
        row.T_world_robot = {v[0], v[1], wrap_angle(v[2])};
        row.T_odom_robot = {v[3], v[4], wrap_angle(v[5])};
        const std::string act = lower(cells[static_cast<size_t>(col["action"])]);
        if (act == "start") {
          row.action = motion::Action::Stop;
        } else {
          const auto a = motion::parse_action(act);
          require(a && motion::is_move(*a), where + "unknown action '" + cells[static_cast<size_t>(col["action"])] +
                                                "' (start, forward, turn_left, turn_right)");
          row.action = *a;
        }
        if (log.has_t && col.count("t")) {
          require(parse_number(cells[static_cast<size_t>(col["t"])], row.t) && std::isfinite(row.t), where + "t is not a finite number");
        }
        if (log.has_collided && col.count("collided")) {
          double c = 0.0;
          require(parse_number(cells[static_cast<size_t>(col["collided"])], c) && (c == 0 || c == 1), where + "collided must be 0 or 1");
          row.collided = c == 1;
        }
        std::vector<double> nums(nn, std::nan(""));
        std::vector<int32_t> codes(nc, -1);
        for (size_t c = 0; c < rf.header.size(); ++c) {
          const auto it = cov_index.find(rf.header[c]);
          if (it == cov_index.end()) continue;
          if (it->second.first) {
            double x;
            require(parse_number(cells[c], x) && std::isfinite(x), where + rf.header[c] + " is not a finite number");
            nums[static_cast<size_t>(it->second.second)] = x;
          } else {
            auto& d = dict[static_cast<size_t>(it->second.second)];
            auto [pos, inserted] = d.emplace(cells[c], static_cast<int32_t>(d.size()));
            if (inserted) log.schema.categorical[static_cast<size_t>(it->second.second)].levels.push_back(cells[c]);
            codes[static_cast<size_t>(it->second.second)] = pos->second;
          }
        }
        // Episode structure: contiguous rows, steps 0, 1, 2, ... with `start` at step 0.
        const bool new_episode = cur_ep < 0 || ep_name != cur_name;
        if (new_episode) {
          require(!finished.count(ep_name), where + "episode '" + ep_name + "' is not contiguous");
          require(row.step == 0, where + "episode '" + ep_name + "' must start at step 0, got " + std::to_string(row.step));
          require(row.action == motion::Action::Stop, where + "step 0's action must be 'start'");
        } else if (row.step != expect_step) {
          if (!skip_bad) throw Error(where + "steps out of order: expected step " + std::to_string(expect_step) + ", got " + std::to_string(row.step));
          // A gap: the row becomes the start of a new segment of the episode.
          if (log.skip_reasons.size() < 20) log.skip_reasons.push_back(where + "step gap, new segment");
          close_episode(rf.line[r]);
          ++segment;
          log.episodes.push_back({ep_name + "#" + std::to_string(segment), static_cast<int>(fi), static_cast<int>(log.rows.size()), 0});
          cur_ep = static_cast<int>(log.episodes.size()) - 1;
          cur_name = ep_name;
          row.action = motion::Action::Stop;
          expect_step = row.step;
        } else {
          require(row.action != motion::Action::Stop, where + "'start' is only for step 0");
        }
        if (new_episode) {
          close_episode(rf.line[r]);
          if (!cur_name.empty()) finished[cur_name] = true;
          segment = 1;
          log.episodes.push_back({ep_name, static_cast<int>(fi), static_cast<int>(log.rows.size()), 0});
          cur_ep = static_cast<int>(log.episodes.size()) - 1;
          cur_name = ep_name;
          expect_step = 0;
        }
        row.episode = cur_ep;
        log.rows.push_back(row);
        log.numeric.insert(log.numeric.end(), nums.begin(), nums.end());
        log.codes.insert(log.codes.end(), codes.begin(), codes.end());
        ++log.episodes[static_cast<size_t>(cur_ep)].num_rows;
        expect_step = row.step + 1;
      } catch (const Error& e) {
        if (!skip_bad) throw;
        ++log.skipped_rows;
        if (log.skip_reasons.size() < 20) log.skip_reasons.push_back(e.what());
      }
    }
    close_episode(rf.line.empty() ? 1 : rf.line.back());
  }
  require(!log.rows.empty(), "measurement logs hold no usable rows");
  return log;
}

void write_log(const std::string& path, const MeasurementLog& log) {
  std::ostringstream out;
  out.precision(10);
  out << "episode,step,action,true_x,true_y,true_theta,odom_x,odom_y,odom_theta";
  if (log.has_t) out << ",t";
  if (log.has_collided) out << ",collided";
  for (const auto& c : log.covariate_order) out << "," << c;
  out << "\n";
  for (size_t r = 0; r < log.rows.size(); ++r) {
    const LogRow& row = log.rows[r];
    out << log.episodes[static_cast<size_t>(row.episode)].name << "," << row.step << ","
        << (row.action == motion::Action::Stop ? std::string("start") : std::string(motion::action_name(row.action)))
        << "," << row.T_world_robot.x << "," << row.T_world_robot.y << "," << row.T_world_robot.theta << ","
        << row.T_odom_robot.x << "," << row.T_odom_robot.y << "," << row.T_odom_robot.theta;
    if (log.has_t) out << "," << row.t;
    if (log.has_collided) out << "," << (row.collided ? 1 : 0);
    for (const auto& c : log.covariate_order) {
      const int ni = log.schema.numeric_index(c);
      if (ni >= 0) out << "," << log.numeric_row(r)[ni];
      else {
        const int ci = log.schema.categorical_index(c);
        const int32_t code = log.codes_row(r)[ci];
        out << "," << (code >= 0 ? log.schema.categorical[static_cast<size_t>(ci)].levels[static_cast<size_t>(code)] : "");
      }
    }
    out << "\n";
  }
  write_text_file(path, out.str());
}

std::vector<Step> make_steps(const MeasurementLog& log) {
  std::vector<Step> steps;
  for (size_t e = 0; e < log.episodes.size(); ++e) {
    const LogEpisode& ep = log.episodes[e];
    for (int r = ep.first_row + 1; r < ep.first_row + ep.num_rows; ++r) {
      const LogRow& a = log.rows[static_cast<size_t>(r - 1)];
      const LogRow& b = log.rows[static_cast<size_t>(r)];
      Step s;
      s.row = r;
      s.episode = static_cast<int>(e);
      s.action = b.action;
      s.previous = a.action;
      s.heading_rad = a.T_world_robot.theta;
      s.u = a.T_world_robot.between(b.T_world_robot);
      s.o = a.T_odom_robot.between(b.T_odom_robot);
      steps.push_back(s);
    }
  }
  return steps;
}

motion::StepContext context(const MeasurementLog& log, const Step& s) {
  motion::StepContext c;
  const LogRow& row = log.rows[static_cast<size_t>(s.row)];
  c.action = s.action;
  c.previous_action = s.previous;
  c.heading_rad = s.heading_rad;
  c.time_s = row.t;
  c.collided = row.collided;
  c.numeric = std::span<const double>(log.numeric_row(static_cast<size_t>(s.row)), log.schema.numeric.size());
  c.categorical_codes = std::span<const int32_t>(log.codes_row(static_cast<size_t>(s.row)), log.schema.categorical.size());
  return c;
}

}  // namespace ans::calib
