#include "trainer/slam_update.h"

#include <torch/nn/functional/loss.h>

#include "common/error.h"

namespace ans::trainer {
namespace F = torch::nn::functional;

void SlamUpdateConfig::validate() const {
  require(lr > 0, "slam update: lr must be positive");
  require(obstacle_coef >= 0 && explored_coef >= 0 && pose_coef >= 0, "slam update: loss coefficients must be >= 0");
  require(obstacle_pos_weight > 0, "slam update: obstacle_pos_weight must be positive");
  require(batch > 0 && updates_per_step >= 0, "slam update: batch must be positive, updates_per_step >= 0");
}

SlamTensors to_tensors(const SlamBatch& b, int S, int V, const torch::Device& device) {
  const int64_t N = b.size;
  const size_t n = static_cast<size_t>(N);
  const bool frames = !b.rgb_prev.empty() || !b.rgb_curr.empty();
  require(N > 0 && (!frames || (b.rgb_prev.size() == n * S * S * 3 && b.rgb_curr.size() == n * S * S * 3)) &&
              b.gt_ego.size() == n * 2 * V * V && (b.gt_ego_prev.empty() || b.gt_ego_prev.size() == n * 2 * V * V) &&
              b.odometry.size() == n * 3 && b.true_change.size() == n * 3,
          "slam update: batch buffers do not match the network's frame_size / vision_range");
  auto u8 = [&](const std::vector<uint8_t>& v) {
    const auto t = torch::from_blob(const_cast<uint8_t*>(v.data()), {N, S, S, 3}, torch::kUInt8);
    return networks::frames_to_tensor(t, device, /*channels_last=*/true);
  };
  auto f32 = [&](const std::vector<float>& v, std::vector<int64_t> shape) {
    return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).to(device, /*copy=*/true);
  };
  SlamTensors t;
  if (frames) {
    t.rgb_prev = u8(b.rgb_prev);
    t.rgb_curr = u8(b.rgb_curr);
  }
  t.odometry = f32(b.odometry, {N, 3});
  t.gt_ego = f32(b.gt_ego, {N, 2, V, V});
  if (!b.gt_ego_prev.empty()) t.gt_ego_prev = f32(b.gt_ego_prev, {N, 2, V, V});
  auto err = f32(b.true_change, {N, 3}) - t.odometry;
  err.select(1, 2).copy_(torch::atan2(err.select(1, 2).sin(), err.select(1, 2).cos()));
  t.pose_error = err;
  return t;
}

SlamTrainer::SlamTrainer(networks::NeuralSlam net, const SlamUpdateConfig& config)
    : net_(std::move(net)),
      cfg_((config.validate(), config)),
      optimizer_(net_->parameters(), torch::optim::AdamOptions(config.lr)),
      device_(net_->parameters().front().device()),
      frame_size_(net_->arch().frame_size),
      vision_range_(net_->arch().vision_range) {}

networks::SlamOutput SlamTrainer::forward(const SlamTensors& t) {
  if (cfg_.depth_input) {
    require(t.gt_ego_prev.defined(), "slam update: --mapper-input depth needs the previous frames' projections");
    return net_->forward_projections(t.gt_ego_prev, t.gt_ego, t.odometry);
  }
  require(t.rgb_prev.defined() && t.rgb_curr.defined(), "slam update: the batch has no frames for the mapper");
  return net_->forward(t.rgb_prev, t.rgb_curr, t.odometry);
}

SlamLosses SlamTrainer::losses(const SlamTensors& t, const networks::SlamOutput& out, torch::Tensor* total) {
  const double pose_odometry = t.pose_error.square().mean().item<double>();
  if (cfg_.depth_input) {  // the maps are the projections: only the pose estimator learns
    const auto pose = F::mse_loss(out.pose_correction, t.pose_error);
    const auto sum = cfg_.pose_coef * pose;
    if (total) *total = sum;
    return {0.0, 0.0, pose.item<double>(), sum.item<double>(), pose_odometry};
  }
  const auto gt_obstacle = t.gt_ego.select(1, 0);
  const auto obstacle =
      cfg_.obstacle_pos_weight == 1.0
          ? F::binary_cross_entropy(out.ego.select(1, 0), gt_obstacle)
          : F::binary_cross_entropy(out.ego.select(1, 0), gt_obstacle,
                                    F::BinaryCrossEntropyFuncOptions().weight(
                                        1.0 + (cfg_.obstacle_pos_weight - 1.0) * gt_obstacle));
  const auto explored = F::binary_cross_entropy(out.ego.select(1, 1), t.gt_ego.select(1, 1));
  const auto pose = F::mse_loss(out.pose_correction, t.pose_error);
  const auto sum = cfg_.obstacle_coef * obstacle + cfg_.explored_coef * explored + cfg_.pose_coef * pose;
  if (total) *total = sum;
  return {obstacle.item<double>(), explored.item<double>(), pose.item<double>(), sum.item<double>(), pose_odometry};
}

SlamLosses SlamTrainer::update(const SlamBatch& batch) {
  net_->train();
  const SlamTensors t = to_tensors(batch, frame_size_, vision_range_, device_);
  const auto out = forward(t);
  torch::Tensor total;
  const SlamLosses l = losses(t, out, &total);
  optimizer_.zero_grad();
  total.backward();
  const double w = static_cast<double>(t.odometry.size(0));
  if (sync_gradients(sync_, net_->parameters(), w)) optimizer_.step();
  sync_buffers(sync_, net_->buffers(), w);
  return l;
}

void SlamTrainer::update_empty() {
  optimizer_.zero_grad();
  if (sync_gradients(sync_, net_->parameters(), 0.0)) optimizer_.step();
  sync_buffers(sync_, net_->buffers(), 0.0);
}

SlamLosses SlamTrainer::evaluate(const SlamBatch& batch, MapScores* obstacle, MapScores* explored) {
  torch::NoGradGuard no_grad;
  net_->eval();
  const SlamTensors t = to_tensors(batch, frame_size_, vision_range_, device_);
  const auto out = forward(t);
  const SlamLosses l = losses(t, out, nullptr);
  auto score = [&](int ch, MapScores* s) {
    if (!s) return;
    const auto p = out.ego.select(1, ch).contiguous().cpu(), g = t.gt_ego.select(1, ch).contiguous().cpu();
    *s += score_map({p.data_ptr<float>(), static_cast<size_t>(p.numel())}, {g.data_ptr<float>(), static_cast<size_t>(g.numel())});
  };
  score(0, obstacle);
  score(1, explored);
  net_->train();
  return l;
}

}  // namespace ans::trainer
