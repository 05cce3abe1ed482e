#pragma once
// Evaluation metrics and the self-contained HTML report of `ans eval`.
// Metrics (Active Neural SLAM / habitat): Cov (m2 explored), %Cov (of the start's explorable region), and for
// PointGoal episodes Succ (stopped within success_m of the goal, by geodesic distance on the scene's navigable
// grid) and SPL = Succ * l / max(p, l), l the start-goal geodesic distance (the episode file's), p the path length.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/policies/agent_stack.h"
#include "server/sim/scene_model.h"

namespace ans::eval {

struct EpisodeMetrics {
  std::string episode_id, scene_id, size_class;
  int steps = 0, collisions = 0;
  double explorable_m2 = 0.0, cov_m2 = 0.0, pct_cov = 0.0, path_length_m = 0.0;
  bool pointgoal = false;                   // the episode had a goal and was run for it
  bool stopped = false, success = false;
  double final_geodesic_m = -1.0, start_geodesic_m = -1.0, spl = 0.0;
  std::string picture;                      // file name under maps/, "" when none
  int attempts = 1;                         // > 1: earlier runs were lost with their server and it was run again
  bool left_map = false;                    // ended early at the edge of the agent's map (a larger --map-size)
};

struct MetricsOptions {
  double success_m = 0.2;
};

// geodesic_start: from the episode file (else computed on the scene's navigable grid).
EpisodeMetrics episode_metrics(const policies::EpisodeRecord& record, const sim::SceneModel& scene,
                               const std::string& size_class, bool pointgoal, std::optional<double> geodesic_start,
                               const MetricsOptions& options = {});

// Means over episodes, overall and per size class: {"episodes", "cov_m2", "pct_cov", ["succ", "spl"]}.
nlohmann::json summarize(const std::vector<EpisodeMetrics>& episodes);
nlohmann::json to_json(const EpisodeMetrics& m);

struct ReportInfo {
  std::string title = "ans eval";
  nlohmann::json run;  // command, server, policy, date, wall time, ...
};
// DIR/index.html: the summary tables, one row per episode, the episode pictures (DIR/maps/*.png) inlined as data
// URIs so the file stands alone.
void write_html_report(const std::filesystem::path& dir, const ReportInfo& info, const nlohmann::json& summary,
                       const std::vector<EpisodeMetrics>& episodes);


}  // namespace ans::eval
