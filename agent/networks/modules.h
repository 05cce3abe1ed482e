#pragma once
// LibTorch modules of Active Neural SLAM. A LibTorch header: include it only from the few .cpp files that do
// network math (agent/networks, trainer/, their tests), never from a widely included header.
//
// Tensors: RGB frames float [N, 3, S, S] in [0, 1] (uint8 / 255, see frames_to_tensor); egocentric maps
// [N, 2, V, V] (obstacle, explored) in the projection.h layout (row 0 farthest, agent at the bottom centre);
// pose changes [N, 3] = (dx forward m, dy left m, dtheta rad) in the previous pose's frame.
#include <torch/nn.h>

#include "agent/networks/arch.h"

namespace ans::networks {

// CUDA when LibTorch sees a GPU, else CPU.
torch::Device default_device();

// uint8 [N, 3, S, S] (or [N, S, S, 3] with channels_last = true) -> float [N, 3, S, S] / 255 on `device`.
torch::Tensor frames_to_tensor(const torch::Tensor& rgb_u8, const torch::Device& device, bool channels_last = false);

// The activation layout for a conv stack: channels-last (NHWC) under bf16, where oneDNN's AMX kernels then skip the
// NCHW <-> blocked reorders around every convolution (~20% of a bf16 SLAM update); unchanged in float32. Values and
// logical shape are the same either way.
torch::Tensor conv_input(const torch::Tensor& x);

// BasicBlock ResNet trunk without the classifier (ResNet18's conv1..layer4 for the paper width).
class ResNetTrunkImpl : public torch::nn::Module {
 public:
  explicit ResNetTrunkImpl(const ResNetArch& arch);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Sequential stem_{nullptr}, stages_{nullptr};
};
TORCH_MODULE(ResNetTrunk);

// Frame -> egocentric 2 x V x V probabilities.
class MapperNetImpl : public torch::nn::Module {
 public:
  MapperNetImpl(const Arch& arch);
  torch::Tensor forward(const torch::Tensor& rgb);  // [N, 3, S, S] -> [N, 2, V, V] in (0, 1)

 private:
  int V_, side_, flat_;
  ResNetTrunk trunk_{nullptr};
  torch::nn::Conv2d reduce_{nullptr};
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
  torch::nn::Sequential deconv_{nullptr};
};
TORCH_MODULE(MapperNet);

// (current prediction, previous prediction moved into the current frame) -> odometry correction [N, 3].
class PoseEstimatorNetImpl : public torch::nn::Module {
 public:
  PoseEstimatorNetImpl(const Arch& arch);
  torch::Tensor forward(const torch::Tensor& ego_curr, const torch::Tensor& ego_prev_in_curr);

 private:
  int flat_;
  torch::nn::Sequential conv_{nullptr};
  torch::nn::Linear fc_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
  torch::nn::Linear head_hidden_[3] = {nullptr, nullptr, nullptr}, head_out_[3] = {nullptr, nullptr, nullptr};
};
TORCH_MODULE(PoseEstimatorNet);

struct SlamOutput {
  torch::Tensor ego;              // [N, 2, V, V] prediction for the current frame (with grad)
  torch::Tensor pose_correction;  // [N, 3] added to the odometry change
};

// The Neural SLAM module: mapper + pose estimator. As the reference, the previous frame's prediction is computed
// without gradient and the pose estimator sees both predictions detached (the pose loss trains it alone).
class NeuralSlamImpl : public torch::nn::Module {
 public:
  NeuralSlamImpl(const Arch& arch);
  // rgb_prev / rgb_curr [N, 3, S, S]; odometry [N, 3] (the noisy pose change between them).
  SlamOutput forward(const torch::Tensor& rgb_prev, const torch::Tensor& rgb_curr, const torch::Tensor& odometry);
  // With the previous prediction already known (the worker keeps it from the last step): one mapper pass.
  SlamOutput forward_with_prev(const torch::Tensor& ego_prev, const torch::Tensor& rgb_curr,
                               const torch::Tensor& odometry);
  // MapperInput::Depth: the egocentric maps are given (depth projections of both frames, [N, 2, V, V]); only the
  // pose estimator runs. out.ego is ego_curr.
  SlamOutput forward_projections(const torch::Tensor& ego_prev, const torch::Tensor& ego_curr,
                                 const torch::Tensor& odometry);
  const Arch& arch() const { return arch_; }
  MapperNet mapper{nullptr};
  PoseEstimatorNet pose{nullptr};

 private:
  Arch arch_;
};
TORCH_MODULE(NeuralSlam);

struct GlobalPolicyOutput {
  torch::Tensor value;      // [N]
  torch::Tensor mean;       // [N, 2] of the Gaussian over the pre-sigmoid goal
  torch::Tensor log_std;    // [2]
};

// Actor-critic over the 8 x G x G map summary; the goal cell is sigmoid(action) * G in the local window.
class GlobalPolicyNetImpl : public torch::nn::Module {
 public:
  GlobalPolicyNetImpl(const Arch& arch);
  // maps [N, 8, G, G]; orientation_bin int64 [N] in [0, 72).
  GlobalPolicyOutput forward(const torch::Tensor& maps, const torch::Tensor& orientation_bin);
  int G() const { return G_; }

 private:
  int G_, flat_;
  torch::nn::Sequential conv_{nullptr};
  torch::nn::Embedding orientation_{nullptr};
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, critic_{nullptr}, actor_mean_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(GlobalPolicyNet);

// Diagonal Gaussian helpers for the global policy's actions [N, 2].
torch::Tensor gaussian_log_prob(const GlobalPolicyOutput& out, const torch::Tensor& action);  // [N]
torch::Tensor gaussian_entropy(const GlobalPolicyOutput& out);                                // [N]
torch::Tensor gaussian_sample(const GlobalPolicyOutput& out, bool deterministic);             // [N, 2]

struct LocalPolicyOutput {
  torch::Tensor logits;  // [N, actions]
  torch::Tensor hidden;  // [N, hidden] GRU state after this step
};

class LocalPolicyNetImpl : public torch::nn::Module {
 public:
  LocalPolicyNetImpl(const Arch& arch);
  // rgb [N, 3, S, S]; bins int64 [N, 3] = (angle, distance, time) (time ignored without a time embedding);
  // hidden [N, H]; masks [N] (0 at an episode start: resets the GRU state).
  LocalPolicyOutput forward(const torch::Tensor& rgb, const torch::Tensor& bins, const torch::Tensor& hidden,
                            const torch::Tensor& masks);
  int hidden_size() const { return hidden_; }

 private:
  int hidden_, flat_, time_bins_;
  ResNetTrunk trunk_{nullptr};
  torch::nn::Conv2d reduce_{nullptr};
  torch::nn::Linear proj_{nullptr}, fc_{nullptr}, policy_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
  torch::nn::Embedding angle_{nullptr}, distance_{nullptr}, time_{nullptr};
  torch::nn::GRUCell gru_{nullptr};
};
TORCH_MODULE(LocalPolicyNet);

// Loads parameters and buffers saved with save_weights (or torch::save of the same module type and arch) into
// `module`, float32 or fp16 files alike; throws ans::Error naming the file on a missing file or mismatched names /
// shapes.
void load_weights(torch::nn::Module& module, const std::string& path);
// fp16: floating-point tensors stored in half precision (half the size: shipped models, models/), loaded back as
// the module's float32.
void save_weights(const torch::nn::Module& module, const std::string& path, bool fp16 = false);
// The same archive in memory: what the trainer broadcasts to workers (idl/weights.idl). `what` names the source in
// errors (e.g. "weights 'slam' v12").
std::string weights_to_bytes(const torch::nn::Module& module);
void weights_from_bytes(torch::nn::Module& module, const std::string& bytes, const std::string& what);

}  // namespace ans::networks
