#include "agent/viz/image.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.h"

namespace ans::viz {
namespace {

std::filesystem::path tmp(const char* name) {
  return std::filesystem::temp_directory_path() / ("ans_viz_test_" + std::to_string(::getpid())) / name;
}

TEST(Image, PngRoundTripKeepsPixels) {
  Image im(5, 3, {10, 20, 30});
  im.set(4, 2, {200, 100, 0});
  const auto path = tmp("a.png");
  write_png(path, im);
  const Image back = read_png(path);
  ASSERT_EQ(back.width, 5);
  ASSERT_EQ(back.height, 3);
  EXPECT_EQ(back.at(0, 0), (Rgb{10, 20, 30}));
  EXPECT_EQ(back.at(4, 2), (Rgb{200, 100, 0}));
  std::filesystem::remove_all(path.parent_path());
}

TEST(Image, HconcatAndResize) {
  const Image a(4, 4, {255, 0, 0}), b(2, 2, {0, 0, 255});
  const Image c = hconcat(a, b);
  EXPECT_EQ(c.width, 6);
  EXPECT_EQ(c.height, 4);
  EXPECT_EQ(c.at(0, 0), (Rgb{255, 0, 0}));
  EXPECT_EQ(c.at(4, 1), (Rgb{0, 0, 255}));
  EXPECT_EQ(c.at(4, 0), (Rgb{255, 255, 255}));  // padding
  const Image r = resize_to_height(b, 6);
  EXPECT_EQ(r.width, 6);
  EXPECT_EQ(r.at(5, 5), (Rgb{0, 0, 255}));
}

TEST(VideoWriter, WritesMjpgAviAndRejectsSizeChange) {
  const auto path = tmp("v.avi");
  {
    VideoWriter v(path, 10.0);
    for (int i = 0; i < 5; ++i) v.write(Image(64, 48, {uint8_t(i * 40), 0, 0}));
    EXPECT_EQ(v.frames(), 5);
    EXPECT_THROW(v.write(Image(32, 32)), ans::Error);
  }
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  std::filesystem::remove_all(path.parent_path());
}

TEST(Image, WritePngOfEmptyImageThrows) { EXPECT_THROW(write_png(tmp("e.png"), Image()), ans::Error); }

}  // namespace
}  // namespace ans::viz
