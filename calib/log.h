#pragma once
// Measurement logs (CSV; docs/CALIBRATION.md): true poses (LiDAR / motion capture), wheel odometry, the action of
// each step and any number of covariate columns (numeric -> continuous, otherwise categorical).
#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "server/motion/action.h"
#include "server/motion/bound_model.h"

namespace ans::calib {

struct LogRow {
  int episode = 0;                                  // index into MeasurementLog::episodes
  int step = 0;
  motion::Action action = motion::Action::Stop;     // Stop = the `start` row
  Pose2 T_world_robot;                              // true pose
  Pose2 T_odom_robot;                               // odometry pose (only increments are used)
  double t = 0.0;
  bool collided = false;
};

struct LogEpisode {
  std::string name;   // the `episode` value as written
  int file = 0;       // index into MeasurementLog::files
  int first_row = 0, num_rows = 0;
};

struct MeasurementLog {
  std::vector<std::string> files;
  std::vector<LogEpisode> episodes;
  std::vector<LogRow> rows;
  bool has_t = false, has_collided = false;
  motion::CovariateSchema schema;           // every other column
  std::vector<std::string> covariate_order; // as in the first file, for writing
  std::vector<double> numeric;              // rows x schema.numeric.size()
  std::vector<int32_t> codes;               // rows x schema.categorical.size()
  size_t skipped_rows = 0;
  std::vector<std::string> skip_reasons;    // the first few, "file:line: why"

  const double* numeric_row(size_t r) const { return numeric.data() + r * schema.numeric.size(); }
  const int32_t* codes_row(size_t r) const { return codes.data() + r * schema.categorical.size(); }
};

// Reads and merges logs (one schema over all files). Bad input throws ans::Error "file:line: problem"; with
// skip_bad the row is skipped and counted instead (a gap in steps starts a new episode segment).
MeasurementLog read_logs(const std::vector<std::string>& paths, bool skip_bad);
void write_log(const std::string& path, const MeasurementLog& log);

// One step = one transition between consecutive rows of an episode.
struct Step {
  int row = 0;  // the row the action led to
  int episode = 0;
  motion::Action action = motion::Action::Forward, previous = motion::Action::Stop;
  double heading_rad = 0.0;  // true heading before the step
  Pose2 u;                   // true increment (robot frame)
  Pose2 o;                   // odometry increment
};

std::vector<Step> make_steps(const MeasurementLog& log);
motion::StepContext context(const MeasurementLog& log, const Step& s);

}  // namespace ans::calib
