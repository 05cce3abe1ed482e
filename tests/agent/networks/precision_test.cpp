// bf16 mixed precision: names, the autocast scope, and each network's outputs in bf16 against float32.
#include <ATen/autocast_mode.h>
#include <torch/nn.h>

#include "agent/networks/arch.h"
#include "agent/networks/modules.h"
#include "agent/networks/precision.h"
#include "common/error.h"

namespace ans::networks {
namespace {

float max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<float>(); }

TEST(Precision, ResolvesNames) {
  EXPECT_EQ(resolve_precision("fp32", false), Precision::fp32);
  EXPECT_EQ(resolve_precision("bf16", false), Precision::bf16);
  EXPECT_EQ(resolve_precision("auto", true), Precision::fp32);
  EXPECT_EQ(resolve_precision("auto", false), cpu_has_amx_bf16() ? Precision::bf16 : Precision::fp32);
  EXPECT_STREQ(precision_name(Precision::bf16), "bf16");
  EXPECT_THROW(resolve_precision("fp16", false), Error);
}

TEST(Precision, ScopeTurnsAutocastOnOnlyInBf16AndRestoresIt) {
  {
    PrecisionOverride p(Precision::fp32);
    MixedPrecisionScope s(false);
    EXPECT_FALSE(at::autocast::is_cpu_enabled());
  }
  PrecisionOverride p(Precision::bf16);
  {
    MixedPrecisionScope outer(false);
    EXPECT_TRUE(at::autocast::is_cpu_enabled());
    {
      MixedPrecisionScope inner(false);
      EXPECT_EQ(torch::matmul(torch::ones({2, 2}), torch::ones({2, 2})).scalar_type(), torch::kBFloat16);
    }
    EXPECT_TRUE(at::autocast::is_cpu_enabled());
  }
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  EXPECT_EQ(torch::matmul(torch::ones({2, 2}), torch::ones({2, 2})).scalar_type(), torch::kFloat32);
}

// Same weights and inputs, eval mode: the bf16 outputs are float32 tensors within rounding of the float32 ones.
TEST(Precision, Bf16OutputsAreFloat32AndCloseToFp32) {
  torch::manual_seed(3);
  const Arch a = Arch::small();
  const int64_t N = 2, S = a.frame_size, G = a.global.G;
  const auto rgb_prev = torch::rand({N, 3, S, S}), rgb = torch::rand({N, 3, S, S});
  const auto odometry = torch::tensor({{0.25f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.17f}});
  const auto maps = torch::rand({N, 8, G, G}), orientation = torch::tensor({3L, 40L});
  const auto bins = torch::tensor({{1L, 2L, 3L}, {30L, 10L, 0L}});
  const auto hidden = torch::rand({N, a.local.hidden}), masks = torch::ones({N});
  NeuralSlam slam(a);
  GlobalPolicyNet global(a);
  LocalPolicyNet local(a);
  slam->eval(), global->eval(), local->eval();
  torch::NoGradGuard no_grad;
  auto run = [&] {
    const auto s = slam->forward(rgb_prev, rgb, odometry);
    const auto g = global->forward(maps, orientation);
    const auto l = local->forward(rgb, bins, hidden, masks);
    return std::vector<torch::Tensor>{s.ego, s.pose_correction, g.value, g.mean, l.logits, l.hidden};
  };
  const auto ref = run();
  std::vector<torch::Tensor> low;
  {
    PrecisionOverride p(Precision::bf16);
    low = run();
  }
  const char* names[] = {"ego", "pose", "value", "mean", "logits", "hidden"};
  // bf16 keeps 8 significant bits (~0.4% per rounding). Measured max differences with these random weights:
  // ego 2.3e-5, pose 2.8e-5, value 5e-6, mean 9e-6, logits 5.5e-5, hidden 2.7e-4.
  const float tolerance[] = {1e-3f, 1e-3f, 1e-3f, 1e-3f, 1e-3f, 3e-3f};
  for (size_t k = 0; k < ref.size(); ++k) {
    EXPECT_EQ(low[k].scalar_type(), torch::kFloat32) << names[k];
    EXPECT_LT(max_abs_diff(low[k], ref[k]), tolerance[k]) << names[k];
    EXPECT_GT(max_abs_diff(low[k], ref[k]), 0.0f) << names[k] << ": bf16 did not change the math at all";
  }
}

}  // namespace
}  // namespace ans::networks
