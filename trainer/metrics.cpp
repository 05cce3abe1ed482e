#include "trainer/metrics.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/error.h"

namespace ans::trainer {

double MapScores::iou() const {
  const int64_t d = true_pos + false_pos + false_neg;
  return d == 0 ? 1.0 : static_cast<double>(true_pos) / d;
}
double MapScores::f1() const {
  const int64_t d = 2 * true_pos + false_pos + false_neg;
  return d == 0 ? 1.0 : 2.0 * true_pos / d;
}
double MapScores::precision() const {
  const int64_t d = true_pos + false_pos;
  return d == 0 ? 1.0 : static_cast<double>(true_pos) / d;
}
double MapScores::recall() const {
  const int64_t d = true_pos + false_neg;
  return d == 0 ? 1.0 : static_cast<double>(true_pos) / d;
}
MapScores& MapScores::operator+=(const MapScores& o) {
  true_pos += o.true_pos, false_pos += o.false_pos, false_neg += o.false_neg, true_neg += o.true_neg;
  return *this;
}

MapScores score_map(std::span<const float> pred, std::span<const float> truth) {
  require(pred.size() == truth.size(), "score_map: prediction and ground truth differ in size");
  MapScores s;
  for (size_t k = 0; k < pred.size(); ++k) {
    const bool p = pred[k] > 0.5f, t = truth[k] > 0.5f;
    s.true_pos += p && t, s.false_pos += p && !t, s.false_neg += !p && t, s.true_neg += !p && !t;
  }
  return s;
}

MetricsLog::MetricsLog(const std::filesystem::path& path) : path_(path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  out_.open(path, std::ios::app);
  require(out_.good(), "metrics '" + path.string() + "': cannot open for writing");
}

void MetricsLog::write(int64_t step, const std::vector<std::pair<std::string, double>>& values) {
  nlohmann::json j;
  j["step"] = step;
  for (const auto& [k, v] : values) j[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  out_ << j.dump() << '\n';
  out_.flush();
  require(out_.good(), "metrics '" + path_.string() + "': write failed");
}

}  // namespace ans::trainer
