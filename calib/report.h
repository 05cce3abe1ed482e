#pragma once
// report.html: self-contained (inline SVG, no scripts, no external files).
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "common/geometry.h"

namespace ans::calib {

struct Trajectory {
  std::string name;
  std::vector<Pose2> poses;
};

struct ReportInput {
  std::string title;
  std::string summary;                    // a plain sentence at the top
  std::vector<std::string> notes;         // e.g. skipped rows
  const nlohmann::json* compare = nullptr;        // compare_metrics of the given model
  const nlohmann::json* compare_fitted = nullptr; // ... of the fitted model (diagnose)
  const nlohmann::json* diagnosis = nullptr;      // Diagnosis::to_json
  std::vector<Trajectory> trajectories;           // measured and simulated, same start
};

std::string report_html(const ReportInput& in);

}  // namespace ans::calib
