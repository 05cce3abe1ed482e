#pragma once
// The Neural SLAM update: BCE(obstacle) + BCE(explored) + 10000 x MSE(pose correction), Adam 1e-4, batch 72, as the
// reference. A LibTorch header: include only from torch TUs.
#include <torch/nn.h>
#include <torch/optim/adam.h>

#include "agent/networks/modules.h"
#include "trainer/gradient_sync.h"
#include "trainer/metrics.h"
#include "trainer/slam_memory.h"

namespace ans::trainer {

struct SlamUpdateConfig {
  double lr = 1e-4;
  double obstacle_coef = 1.0, explored_coef = 1.0, pose_coef = 10000.0;
  // Weight of the obstacle channel's positive cells in its BCE (1 = the reference's plain BCE). A deviation, opt-in
  // (--obstacle-pos-weight): obstacle cells are a few percent of the patch, docs/LEARNING.md "SLAM".
  double obstacle_pos_weight = 1.0;
  int batch = 72;
  int updates_per_step = 10;  // schedule: SLAM updates per step of all environments
  // --mapper-input depth (networks/arch.h): the maps are the batch's projections, only the pose loss trains.
  bool depth_input = false;
  void validate() const;
};

struct SlamLosses {
  double obstacle = 0, explored = 0, pose = 0, total = 0;
  double pose_odometry = 0;  // MSE of no correction (raw odometry) against the same target: pose < this = it helps
};

struct SlamTensors {
  torch::Tensor rgb_prev, rgb_curr;  // [N, 3, S, S] float in [0, 1]; undefined when the batch has no frames
  torch::Tensor odometry;            // [N, 3]
  torch::Tensor gt_ego, gt_ego_prev;  // [N, 2, V, V] (gt_ego_prev undefined when the batch has none)
  torch::Tensor pose_error;          // [N, 3] = true change - odometry (angle wrapped): the correction's target
};
SlamTensors to_tensors(const SlamBatch& batch, int frame_size, int vision_range, const torch::Device& device);

class SlamTrainer {
 public:
  SlamTrainer(networks::NeuralSlam net, const SlamUpdateConfig& config);
  SlamLosses update(const SlamBatch& batch);  // one Adam step, train mode
  // Data-parallel: this rank has no batch for an update the others run; takes part in the average with weight 0.
  void update_empty();
  void set_sync(GradientSync* sync) { sync_ = sync; }
  // No gradient, eval mode (restores train mode); adds the thresholded maps' scores when asked.
  SlamLosses evaluate(const SlamBatch& batch, MapScores* obstacle = nullptr, MapScores* explored = nullptr);
  torch::optim::Adam& optimizer() { return optimizer_; }
  networks::NeuralSlam& net() { return net_; }

 private:
  SlamLosses losses(const SlamTensors& t, const networks::SlamOutput& out, torch::Tensor* total);
  networks::SlamOutput forward(const SlamTensors& t);
  networks::NeuralSlam net_;
  SlamUpdateConfig cfg_;
  torch::optim::Adam optimizer_;
  GradientSync* sync_ = nullptr;
  torch::Device device_;
  int frame_size_, vision_range_;
};

}  // namespace ans::trainer
