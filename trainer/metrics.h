#pragma once
// Training metrics (no LibTorch): map quality against ground truth and a JSON-lines log.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace ans::trainer {

// Binary scores of a predicted map against ground truth (both thresholded at 0.5). With no positive cells in either
// map, IoU and F1 are 1 (nothing to find, nothing claimed).
struct MapScores {
  int64_t true_pos = 0, false_pos = 0, false_neg = 0, true_neg = 0;
  double iou() const;
  double f1() const;
  double precision() const;
  double recall() const;
  MapScores& operator+=(const MapScores& o);
};

// pred and truth of equal length; throws ans::Error otherwise.
MapScores score_map(std::span<const float> pred, std::span<const float> truth);

// One JSON object per line ({"step": .., "name": value, ...}), flushed per record, so a crashed run keeps its log.
class MetricsLog {
 public:
  explicit MetricsLog(const std::filesystem::path& path);  // appends; creates parent folders
  void write(int64_t step, const std::vector<std::pair<std::string, double>>& values);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace ans::trainer
