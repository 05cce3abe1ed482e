// ResNet trunk, mapper, pose estimator, Neural SLAM module, device and weight-file helpers.
#include <torch/cuda.h>
#include <torch/nn.h>
#include <torch/serialize.h>

#include <filesystem>
#include <sstream>

#include "agent/networks/modules.h"
#include "agent/networks/pack.h"
#include "agent/networks/precision.h"
#include "agent/networks/spatial.h"
#include "common/error.h"

namespace ans::networks {
namespace nn = torch::nn;

torch::Device default_device() { return torch::cuda::is_available() ? torch::Device(torch::kCUDA) : torch::kCPU; }

torch::Tensor frames_to_tensor(const torch::Tensor& rgb_u8, const torch::Device& device, bool channels_last) {
  require(rgb_u8.dim() == 4 && rgb_u8.scalar_type() == torch::kUInt8, "frames_to_tensor: expected uint8 [N, ., ., .]");
  auto x = rgb_u8.to(device, /*non_blocking=*/true);
  if (channels_last) x = x.permute({0, 3, 1, 2});
  require(x.size(1) == 3, "frames_to_tensor: expected 3 colour channels");
  return x.to(torch::kFloat32).div_(255.0f).contiguous();
}

torch::Tensor conv_input(const torch::Tensor& x) {
  return precision() == Precision::bf16 ? x.contiguous(at::MemoryFormat::ChannelsLast) : x;
}

namespace {

class BasicBlockImpl : public nn::Module {
 public:
  BasicBlockImpl(int in, int out, int stride) {
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
    bn1_ = register_module("bn1", nn::BatchNorm2d(out));
    conv2_ = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)));
    bn2_ = register_module("bn2", nn::BatchNorm2d(out));
    if (stride != 1 || in != out) {
      down_ = register_module("downsample",
                              nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, out, 1).stride(stride).bias(false)),
                                             nn::BatchNorm2d(out)));
    }
  }
  torch::Tensor forward(const torch::Tensor& x) {
    auto y = torch::relu(bn1_(conv1_(x)));
    y = bn2_(conv2_(y));
    return torch::relu(y + (down_ ? down_->forward(x) : x));
  }

 private:
  nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
  nn::Sequential down_{nullptr};
};
TORCH_MODULE(BasicBlock);

// Output size of a module on a dummy input (as the reference sizes its FC layers).
int64_t flat_size(const std::function<torch::Tensor(const torch::Tensor&)>& f, torch::IntArrayRef shape) {
  torch::NoGradGuard no_grad;
  return f(torch::zeros(shape)).numel();
}

}  // namespace

ResNetTrunkImpl::ResNetTrunkImpl(const ResNetArch& a) {
  const int w = a.width;
  stem_ = register_module("stem", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(3, w, 7).stride(2).padding(3).bias(false)),
                                                 nn::BatchNorm2d(w), nn::ReLU(),
                                                 nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1))));
  stages_ = register_module("stages", nn::Sequential());
  int in = w;
  for (int stage = 0; stage < 4; ++stage) {
    const int out = w << stage;
    for (int b = 0; b < a.blocks[stage]; ++b) {
      stages_->push_back(BasicBlock(in, out, (b == 0 && stage > 0) ? 2 : 1));
      in = out;
    }
  }
  // torchvision's initialisation (no pretrained weights exist here: trained from scratch).
  for (auto& m : modules(/*include_self=*/false)) {
    if (auto* conv = m->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* bn = m->as<nn::BatchNorm2d>()) {
      nn::init::ones_(bn->weight);
      nn::init::zeros_(bn->bias);
    }
  }
}

torch::Tensor ResNetTrunkImpl::forward(const torch::Tensor& x) { return stages_->forward(stem_->forward(x)); }

MapperNetImpl::MapperNetImpl(const Arch& arch) : V_(arch.vision_range), side_(arch.vision_range / 8) {
  arch.validate();
  const auto& m = arch.mapper;
  trunk_ = register_module("trunk", ResNetTrunk(m.trunk));
  reduce_ = register_module("reduce", nn::Conv2d(nn::Conv2dOptions(m.trunk.out_channels(), m.reduce_channels, 1)));
  const int S = arch.frame_size;
  flat_ = static_cast<int>(flat_size([&](const torch::Tensor& x) { return reduce_(trunk_(x)); }, {1, 3, S, S}));
  fc1_ = register_module("fc1", nn::Linear(flat_, m.hidden));
  fc2_ = register_module("fc2", nn::Linear(m.hidden, 64 * side_ * side_));
  dropout_ = register_module("dropout", nn::Dropout(m.dropout));
  auto deconv = [](int in, int out) { return nn::ConvTranspose2d(nn::ConvTranspose2dOptions(in, out, 4).stride(2).padding(1)); };
  deconv_ = register_module("deconv", nn::Sequential(deconv(64, 32), nn::ReLU(), deconv(32, 16), nn::ReLU(), deconv(16, 2)));
}

torch::Tensor MapperNetImpl::forward(const torch::Tensor& rgb) {
  torch::Tensor logits;
  {
    MixedPrecisionScope mixed(rgb.is_cuda());
    auto x = torch::relu(reduce_(trunk_(conv_input(rgb)))).flatten(1);
    x = dropout_(torch::relu(fc1_(x)));
    x = torch::relu(fc2_(x)).view({-1, 64, side_, side_});
    logits = deconv_->forward(x);
  }
  // The sigmoid (and the BCE after it) in float32: bf16 resolves probabilities near 0 / 1 only to ~0.004.
  return torch::sigmoid(logits.to(torch::kFloat32));
}

PoseEstimatorNetImpl::PoseEstimatorNetImpl(const Arch& arch) {
  arch.validate();
  const auto& p = arch.pose;
  conv_ = register_module("conv", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(4, p.channels[0], 4).stride(2)), nn::ReLU(),
                                                 nn::Conv2d(nn::Conv2dOptions(p.channels[0], p.channels[1], 4).stride(2)),
                                                 nn::ReLU(), nn::Conv2d(nn::Conv2dOptions(p.channels[1], p.channels[2], 3)),
                                                 nn::ReLU()));
  const int V = arch.vision_range;
  flat_ = static_cast<int>(flat_size([&](const torch::Tensor& x) { return conv_->forward(x); }, {1, 4, V, V}));
  fc_ = register_module("fc", nn::Linear(flat_, p.hidden));
  dropout_ = register_module("dropout", nn::Dropout(p.dropout));
  const char* names[3] = {"x", "y", "theta"};
  for (int k = 0; k < 3; ++k) {
    head_hidden_[k] = register_module(std::string("head_") + names[k], nn::Linear(p.hidden, p.head_hidden));
    head_out_[k] = register_module(std::string("out_") + names[k], nn::Linear(p.head_hidden, 1));
  }
}

torch::Tensor PoseEstimatorNetImpl::forward(const torch::Tensor& ego_curr, const torch::Tensor& ego_prev_in_curr) {
  torch::Tensor x;
  {
    MixedPrecisionScope mixed(ego_curr.is_cuda());
    x = conv_->forward(conv_input(torch::cat({ego_curr, ego_prev_in_curr}, 1))).flatten(1);
    x = torch::relu(fc_(x)).to(torch::kFloat32);
  }
  // The three regression heads stay float32: pose changes are a few cm, bf16 keeps only ~3 significant digits.
  x = dropout_(x);
  std::vector<torch::Tensor> out;
  for (int k = 0; k < 3; ++k) out.push_back(head_out_[k](torch::relu(head_hidden_[k](x))));
  return torch::cat(out, 1);
}

NeuralSlamImpl::NeuralSlamImpl(const Arch& arch) : arch_(arch) {
  mapper = register_module("mapper", MapperNet(arch));
  pose = register_module("pose", PoseEstimatorNet(arch));
}

SlamOutput NeuralSlamImpl::forward(const torch::Tensor& rgb_prev, const torch::Tensor& rgb_curr,
                                   const torch::Tensor& odometry) {
  torch::Tensor ego_prev;
  {
    torch::NoGradGuard no_grad;
    ego_prev = mapper(rgb_prev);
  }
  return forward_with_prev(ego_prev, rgb_curr, odometry);
}

SlamOutput NeuralSlamImpl::forward_projections(const torch::Tensor& ego_prev, const torch::Tensor& ego_curr,
                                               const torch::Tensor& odometry) {
  require(odometry.dim() == 2 && odometry.size(1) == 3 && odometry.size(0) == ego_curr.size(0) &&
              ego_prev.sizes() == ego_curr.sizes(),
          "neural slam: projections must be two [N, 2, V, V] and odometry [N, 3] of one batch size");
  SlamOutput out;
  out.ego = ego_curr;
  torch::Tensor prev_in_curr;
  {
    torch::NoGradGuard no_grad;
    prev_in_curr = warp_ego_to_current(ego_prev.detach(), odometry, arch_.cell_m);
  }
  out.pose_correction = pose(ego_curr.detach(), prev_in_curr);
  return out;
}

SlamOutput NeuralSlamImpl::forward_with_prev(const torch::Tensor& ego_prev, const torch::Tensor& rgb_curr,
                                             const torch::Tensor& odometry) {
  require(odometry.dim() == 2 && odometry.size(1) == 3 && odometry.size(0) == rgb_curr.size(0),
          "neural slam: odometry must be [N, 3] with the frames' batch size");
  // The mapper's prediction (with grad, for its losses) takes the place of the current projection.
  return forward_projections(ego_prev, mapper(rgb_curr), odometry);
}

namespace {

// Module::save / Module::load's layout (parameters and buffers by name, one nested archive per child), with
// floating-point tensors stored as `float_type` (fp16 for shipped weights) and converted to the module's dtype on
// load, shapes checked (copy_ alone would broadcast a mismatch).
void write_module(const torch::nn::Module& m, torch::serialize::OutputArchive& a, c10::ScalarType float_type) {
  auto stored = [&](const torch::Tensor& t) { return t.is_floating_point() ? t.to(float_type) : t; };
  for (const auto& p : m.named_parameters(/*recurse=*/false)) a.write(p.key(), stored(p.value()), false);
  for (const auto& b : m.named_buffers(/*recurse=*/false)) a.write(b.key(), stored(b.value()), true);
  for (const auto& c : m.named_children()) {
    if (!c.value()->is_serializable()) continue;
    torch::serialize::OutputArchive child(a.compilation_unit());
    write_module(*c.value(), child, float_type);
    a.write(c.key(), child);
  }
}

void read_module(torch::nn::Module& m, torch::serialize::InputArchive& a, const std::string& prefix) {
  auto take = [&](const std::string& key, torch::Tensor& into, bool is_buffer) {
    torch::Tensor t;
    a.read(key, t, is_buffer);
    require(t.sizes() == into.sizes(), "tensor " + prefix + key + " has another shape");
    into.copy_(t.to(into.device(), into.scalar_type()));
  };
  for (auto& p : m.named_parameters(false)) take(p.key(), p.value(), false);
  for (auto& b : m.named_buffers(false)) take(b.key(), b.value(), true);
  for (auto& c : m.named_children()) {
    if (!c.value()->is_serializable()) continue;
    torch::serialize::InputArchive child;
    a.read(c.key(), child);
    read_module(*c.value(), child, prefix + c.key() + ".");
  }
}

}  // namespace

void save_weights(const torch::nn::Module& module, const std::string& path, bool fp16) {
  try {
    torch::serialize::OutputArchive archive;
    if (fp16) {
      torch::NoGradGuard no_grad;
      write_module(module, archive, torch::kHalf);
    } else {
      module.save(archive);
    }
    const std::string tmp = path + ".tmp";
    archive.save_to(tmp);
    std::filesystem::rename(tmp, path);
  } catch (const std::exception& e) {
    throw Error("weights '" + path + "': cannot write: " + e.what());
  }
}

void load_weights(torch::nn::Module& module, const std::string& path) {
  require(std::filesystem::is_regular_file(path), "weights '" + path + "': no such file");
  try {
    const auto params = module.parameters();
    torch::serialize::InputArchive archive;
    archive.load_from(path, params.empty() ? torch::Device(torch::kCPU) : params.front().device());
    torch::NoGradGuard no_grad;
    read_module(module, archive, "");
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    throw Error("weights '" + path + "': does not match this network: " + msg.substr(0, msg.find('\n')));
  } catch (const Error& e) {
    throw Error("weights '" + path + "': does not match this network: " + e.what());
  }
}

std::string weights_to_bytes(const torch::nn::Module& module) {
  torch::serialize::OutputArchive archive;
  module.save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return std::move(out).str();
}

void weights_from_bytes(torch::nn::Module& module, const std::string& bytes, const std::string& what) {
  try {
    const auto params = module.parameters();
    std::istringstream in(bytes);
    torch::serialize::InputArchive archive;
    archive.load_from(in, params.empty() ? torch::Device(torch::kCPU) : params.front().device());
    module.load(archive);
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    throw Error(what + ": does not match this network: " + msg.substr(0, msg.find('\n')));
  }
}

void pack_weights_dir(const std::string& arch_name, const std::filesystem::path& in,
                      const std::filesystem::path& out) {
  const Arch arch = Arch::by_name(arch_name);
  std::filesystem::create_directories(out);
  auto pack = [&](torch::nn::Module& m, const char* file) {
    load_weights(m, (in / file).string());
    save_weights(m, (out / file).string(), /*fp16=*/true);
  };
  NeuralSlam slam(arch);
  GlobalPolicyNet global(arch);
  LocalPolicyNet local(arch);
  pack(*slam, "slam.pt");
  pack(*global, "global.pt");
  pack(*local, "local.pt");
  for (const char* info : {"slam_pose.json", "slam.json"})
    if (std::filesystem::exists(in / info))
      std::filesystem::copy_file(in / info, out / info, std::filesystem::copy_options::overwrite_existing);
}

}  // namespace ans::networks
