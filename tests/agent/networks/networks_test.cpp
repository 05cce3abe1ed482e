// Shapes of every network for every arch (paper with batch 1), the reference sizes of --arch paper, weight files.
#include <torch/nn.h>

#include <filesystem>

#include "agent/networks/arch.h"
#include "agent/networks/binning.h"
#include "agent/networks/modules.h"
#include "common/error.h"

namespace ans::networks {
namespace {

int64_t count_params(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

std::vector<int64_t> shape_of(const torch::nn::Module& m, const std::string& name) {
  const auto params = m.named_parameters();
  const auto* p = params.find(name);
  EXPECT_NE(p, nullptr) << name;
  return p ? p->sizes().vec() : std::vector<int64_t>{};
}

class EveryArch : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryArch, NetworksHaveTheDocumentedShapes) {
  torch::manual_seed(1);
  const Arch a = Arch::by_name(GetParam());
  const int64_t N = a.name == "paper" ? 1 : 2, S = a.frame_size, V = a.vision_range, G = a.global.G;
  const auto rgb = torch::rand({N, 3, S, S});

  NeuralSlam slam(a);
  const auto out = slam->forward(rgb, torch::rand({N, 3, S, S}), torch::zeros({N, 3}));
  EXPECT_EQ(out.ego.sizes().vec(), (std::vector<int64_t>{N, 2, V, V}));
  EXPECT_EQ(out.pose_correction.sizes().vec(), (std::vector<int64_t>{N, 3}));
  EXPECT_GT(out.ego.min().item<float>(), 0.0f);
  EXPECT_LT(out.ego.max().item<float>(), 1.0f);

  GlobalPolicyNet global(a);
  const auto g = global->forward(torch::rand({N, 8, G, G}), torch::randint(0, 72, {N}, torch::kLong));
  EXPECT_EQ(g.value.sizes().vec(), (std::vector<int64_t>{N}));
  EXPECT_EQ(g.mean.sizes().vec(), (std::vector<int64_t>{N, 2}));
  const auto action = gaussian_sample(g, false);
  EXPECT_EQ(gaussian_log_prob(g, action).sizes().vec(), (std::vector<int64_t>{N}));
  EXPECT_EQ(gaussian_entropy(g).sizes().vec(), (std::vector<int64_t>{N}));

  LocalPolicyNet local(a);
  const int64_t H = a.local.hidden;
  auto bins = torch::stack({torch::randint(0, kAngleBins, {N}, torch::kLong),
                            torch::randint(0, kDistanceBins, {N}, torch::kLong),
                            torch::randint(0, 25, {N}, torch::kLong)}, 1);
  const auto l = local->forward(rgb, bins, torch::zeros({N, H}), torch::ones({N}));
  EXPECT_EQ(l.logits.sizes().vec(), (std::vector<int64_t>{N, a.local.actions}));
  EXPECT_EQ(l.hidden.sizes().vec(), (std::vector<int64_t>{N, H}));
}

INSTANTIATE_TEST_SUITE_P(Arch, EveryArch, ::testing::Values("paper", "small", "tiny"));

TEST(PaperArch, MatchesTheReferenceSizes) {
  const Arch a = Arch::paper();
  // ResNet18 without its classifier: 11,689,512 - 513,000 parameters.
  EXPECT_EQ(count_params(*ResNetTrunk(a.mapper.trunk)), 11176512);
  NeuralSlam slam(a);
  EXPECT_EQ(shape_of(*slam->mapper, "fc1.weight"), (std::vector<int64_t>{1024, 1024}));  // 64 x 4 x 4 -> 1024
  EXPECT_EQ(shape_of(*slam->mapper, "fc2.weight"), (std::vector<int64_t>{4096, 1024}));
  EXPECT_EQ(shape_of(*slam->pose, "fc.weight"), (std::vector<int64_t>{1024, 2304}));     // 16 x 12 x 12
  EXPECT_EQ(shape_of(*slam->pose, "head_x.weight"), (std::vector<int64_t>{128, 1024}));
  GlobalPolicyNet global(a);
  EXPECT_EQ(shape_of(*global, "fc1.weight"), (std::vector<int64_t>{512, 15 * 15 * 32 + 8}));
  EXPECT_EQ(shape_of(*global, "fc2.weight"), (std::vector<int64_t>{256, 512}));
  LocalPolicyNet local(a);
  EXPECT_EQ(shape_of(*local, "proj.weight"), (std::vector<int64_t>{496, 1024}));  // 512 - 2 x 8 embeddings
  EXPECT_EQ(shape_of(*local, "gru.weight_hh"), (std::vector<int64_t>{3 * 512, 512}));
}

TEST(Arch, RejectsBadConfigs) {
  EXPECT_THROW(Arch::by_name("huge"), Error);
  Arch a = Arch::tiny();
  a.vision_range = 20;
  EXPECT_THROW(a.validate(), Error);
  a = Arch::tiny();
  a.local.hidden = a.local.embeddings_dim();
  EXPECT_THROW(a.validate(), Error);
  a = Arch::tiny();
  a.frame_size = 48;
  EXPECT_THROW(NeuralSlam{a}, Error);
}

TEST(Binning, FollowsTheReferenceEdges) {
  EXPECT_EQ(angle_bin(0.0), 0);
  EXPECT_EQ(angle_bin(4.99), 0);
  EXPECT_EQ(angle_bin(5.0), 1);
  EXPECT_EQ(angle_bin(-5.0), 71);
  EXPECT_EQ(angle_bin(725.0), 1);
  EXPECT_EQ(distance_bin(-1.0), 0);
  EXPECT_EQ(distance_bin(0.12), 2);
  EXPECT_EQ(distance_bin(0.25), 5);
  EXPECT_EQ(distance_bin(2.99), 15);
  EXPECT_EQ(distance_bin(3.0), 16);
  EXPECT_EQ(distance_bin(9.99), 22);
  EXPECT_EQ(distance_bin(50.0), 23);
  EXPECT_EQ(time_bin(30, 25), 24);
  EXPECT_EQ(time_bin(-3, 25), 0);
}

TEST(Weights, RoundTripGivesIdenticalOutputs) {
  const Arch a = Arch::tiny();
  const auto path = (std::filesystem::temp_directory_path() / "ans_networks_test_weights.pt").string();
  torch::manual_seed(3);
  NeuralSlam src(a);
  // Train-mode BatchNorm statistics must travel too: run a forward pass to move them off their defaults.
  src->forward(torch::rand({4, 3, a.frame_size, a.frame_size}), torch::rand({4, 3, a.frame_size, a.frame_size}),
               torch::zeros({4, 3}));
  save_weights(*src, path);
  torch::manual_seed(4);
  NeuralSlam dst(a);
  load_weights(*dst, path);
  src->eval();
  dst->eval();
  const auto x = torch::rand({2, 3, a.frame_size, a.frame_size});
  const auto odo = torch::rand({2, 3}) * 0.1;
  const auto o1 = src->forward(x, x.flip(3), odo), o2 = dst->forward(x, x.flip(3), odo);
  EXPECT_TRUE(torch::equal(o1.ego, o2.ego));
  EXPECT_TRUE(torch::equal(o1.pose_correction, o2.pose_correction));

  GlobalPolicyNet wrong(a);
  EXPECT_THROW(load_weights(*wrong, path), Error);
  EXPECT_THROW(load_weights(*dst, path + ".missing"), Error);
  std::filesystem::remove(path);
}

// Shipped models are stored in fp16: half the bytes, loaded back as float32 with the fp16-rounded values.
TEST(Weights, Fp16FilesAreHalfTheSizeAndLoadAsFloat) {
  const Arch a = Arch::tiny();
  const auto dir = std::filesystem::temp_directory_path() / ("ans_networks_fp16_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  torch::manual_seed(3);
  LocalPolicyNet src(a);
  save_weights(*src, (dir / "f32.pt").string());
  save_weights(*src, (dir / "f16.pt").string(), /*fp16=*/true);
  const auto f32 = std::filesystem::file_size(dir / "f32.pt"), f16 = std::filesystem::file_size(dir / "f16.pt");
  EXPECT_LT(f16, 0.6 * f32) << f16 << " vs " << f32 << " bytes";
  torch::manual_seed(4);
  LocalPolicyNet dst(a);
  load_weights(*dst, (dir / "f16.pt").string());
  const auto ps = src->named_parameters(), pd = dst->named_parameters();
  ASSERT_EQ(ps.size(), pd.size());
  for (const auto& p : ps) {
    const torch::Tensor d = pd[p.key()];
    EXPECT_EQ(d.scalar_type(), torch::kFloat32) << p.key();
    EXPECT_TRUE(torch::equal(d, p.value().to(torch::kHalf).to(torch::kFloat32))) << p.key();
  }
  GlobalPolicyNet wrong(a);
  EXPECT_THROW(load_weights(*wrong, (dir / "f16.pt").string()), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ans::networks
