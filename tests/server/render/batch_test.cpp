// Batched rendering: one call over many agents in two scenes gives exactly the frames of one-by-one rendering,
// whatever the thread count, and steady-state rendering reuses the same buffers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <random>

#include "common/rng.h"
#include "server/render/renderer.h"
#include "tests/server/render/test_meshes.h"

namespace ans::render {
namespace {

TEST(RendererBatch, BatchedEqualsOneByOne) {
  const auto room = RenderScene::build(testing::box_room(-2, 3, -1.5f, 2.5f, 2.6f));
  const auto golden = RenderScene::build(testing::golden_scene());
  CameraConfig cam;
  cam.width = 38;  // partial tiles
  cam.height = 30;
  cam.material_ids = true;
  cam.pitch_deg = -10.0;
  Rng rng = make_rng(3);
  std::uniform_real_distribution<double> u(0.2, 0.8), heading(-kPi, kPi);
  std::vector<View> views;
  for (int i = 0; i < 9; ++i) {
    const RenderScene* s = i % 3 == 0 ? room.get() : golden.get();
    const auto lo = s->bounds_min(), hi = s->bounds_max();
    views.emplace_back(s, Pose2{lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()), heading(rng)},
                       0.0);
  }
  FrameBatch batch;
  Renderer(cam, 2).render(views, batch);
  ASSERT_EQ(batch.size(), views.size());
  const Renderer single(cam, 1);
  FrameBatch one;
  for (size_t i = 0; i < views.size(); ++i) {
    single.render(std::span(&views[i], 1), one);
    EXPECT_TRUE(std::ranges::equal(one.rgb(0), batch.rgb(i))) << "view " << i;
    EXPECT_TRUE(std::ranges::equal(one.depth(0), batch.depth(i))) << "view " << i;
    EXPECT_TRUE(std::ranges::equal(one.material_id(0), batch.material_id(i))) << "view " << i;
  }
  // Views of different scenes really differ (the test would pass trivially on a blank image otherwise).
  EXPECT_FALSE(std::ranges::equal(batch.rgb(0), batch.rgb(1)));
  // Depth-only rendering produces the same depth.
  FrameBatch raw;
  Renderer(cam, 2).render_depth_only(views, raw);
  EXPECT_TRUE(std::ranges::equal(raw.depth_all(), batch.depth_all()));
}

// The AVX-512 shader (picked where the CPU has it) and the portable one agree within FMA rounding: at most 1 level
// per channel. ANS_RENDER_PORTABLE_SHADER=1 selects the portable one when a renderer is constructed.
TEST(RendererBatch, Avx512AndPortableShadersAgree) {
  const auto golden = RenderScene::build(testing::golden_scene());
  const auto room = RenderScene::build(testing::box_room(-2, 3, -1.5f, 2.5f, 2.6f));
  CameraConfig cam;
  cam.width = 38;
  cam.height = 30;
  cam.pitch_deg = -10.0;
  std::vector<View> views;
  for (int i = 0; i < 8; ++i)
    views.emplace_back(i % 2 ? golden.get() : room.get(), Pose2{0.6 + 0.3 * i, 0.8 + 0.1 * i, 0.8 * i}, 0.0);
  FrameBatch fast, portable;
  Renderer(cam, 2).render(views, fast);
  ::setenv("ANS_RENDER_PORTABLE_SHADER", "1", 1);
  const Renderer portable_renderer(cam, 2);
  ::unsetenv("ANS_RENDER_PORTABLE_SHADER");
  portable_renderer.render(views, portable);
  int max_diff = 0;
  for (size_t i = 0; i < fast.rgb_all().size(); ++i)
    max_diff = std::max(max_diff, std::abs(int{fast.rgb_all()[i]} - int{portable.rgb_all()[i]}));
  EXPECT_LE(max_diff, 1);
  EXPECT_TRUE(std::ranges::equal(fast.depth_all(), portable.depth_all()));
  EXPECT_GT(*std::ranges::max_element(fast.rgb_all()), 0);  // not trivially equal blank images
}

TEST(RendererBatch, SteadyStateReusesBuffers) {
  const auto room = RenderScene::build(testing::box_room(-2, 3, -1.5f, 2.5f, 2.6f));
  const Renderer renderer(CameraConfig{}, 2);
  const std::vector<View> views(4, View(room.get(), Pose2{0.5, 0.5, 1.0}, 0.0));
  FrameBatch out;
  renderer.render(views, out);
  const uint8_t* rgb = out.rgb_all().data();
  const float* depth = out.depth_all().data();
  for (int i = 0; i < 3; ++i) renderer.render(views, out);
  EXPECT_EQ(out.rgb_all().data(), rgb);
  EXPECT_EQ(out.depth_all().data(), depth);
  EXPECT_EQ(out.rgb_all().size(), 4u * 128 * 128 * 3);
  EXPECT_EQ(out.depth_all().size(), 4u * 128 * 128);
  EXPECT_TRUE(out.material_id_all().empty());
  // A smaller batch keeps the allocation, and an empty batch is a valid no-op.
  renderer.render(std::span(views).first(2), out);
  EXPECT_EQ(out.size(), 2u);
  EXPECT_EQ(out.rgb_all().data(), rgb);
  renderer.render({}, out);
  EXPECT_EQ(out.size(), 0u);
}

}  // namespace
}  // namespace ans::render
