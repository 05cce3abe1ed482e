#include "agent/viz/image.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/error.h"

namespace ans::viz {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3) {
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = fill.r;
    rgb[i + 1] = fill.g;
    rgb[i + 2] = fill.b;
  }
}

namespace {
cv::Mat to_bgr(const Image& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}
}  // namespace

void write_png(const std::filesystem::path& path, const Image& image) {
  require(image.width > 0 && image.height > 0, "write_png: empty image for " + path.string());
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  require(cv::imwrite(path.string(), to_bgr(image)), "write_png: cannot write " + path.string());
}

Image read_png(const std::filesystem::path& path) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  require(!bgr.empty(), "read_png: cannot read " + path.string());
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  Image out(rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y) std::copy_n(rgb.ptr<uint8_t>(y), rgb.cols * 3, &out.rgb[size_t(y) * rgb.cols * 3]);
  return out;
}

Image hconcat(const Image& left, const Image& right) {
  Image out(left.width + right.width, std::max(left.height, right.height));
  auto blit = [&](const Image& src, int x0) {
    const int y0 = (out.height - src.height) / 2;
    for (int y = 0; y < src.height; ++y)
      std::copy_n(&src.rgb[size_t(y) * src.width * 3], size_t(src.width) * 3,
                  &out.rgb[(size_t(y + y0) * out.width + x0) * 3]);
  };
  blit(left, 0);
  blit(right, left.width);
  return out;
}

Image resize_to_height(const Image& image, int height) {
  require(image.height > 0 && height > 0, "resize_to_height: empty image or height");
  const int width = std::max(1, static_cast<int>(std::lround(double(image.width) * height / image.height)));
  Image out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      out.set(x, y, image.at(std::min(image.width - 1, x * image.width / width),
                             std::min(image.height - 1, y * image.height / height)));
  return out;
}

struct VideoWriter::Impl {
  cv::VideoWriter writer;
  int width = 0, height = 0;
};

VideoWriter::VideoWriter(const std::filesystem::path& path, double fps)
    : impl_(std::make_unique<Impl>()), path_(path), fps_(fps) {
  require(fps > 0.0, "video: fps must be > 0 for " + path.string());
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::write(const Image& frame) {
  if (!impl_->writer.isOpened()) {
    // Opened on the first frame, which fixes the size. MJPG wants even sizes.
    impl_->width = frame.width & ~1;
    impl_->height = frame.height & ~1;
    require(impl_->width > 0 && impl_->height > 0, "video: empty frame for " + path_.string());
    impl_->writer.open(path_.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_,
                       cv::Size(impl_->width, impl_->height));
    require(impl_->writer.isOpened(), "video: cannot open " + path_.string() + " for MJPG writing");
  }
  require((frame.width & ~1) == impl_->width && (frame.height & ~1) == impl_->height,
          "video: frame size changed in " + path_.string());
  cv::Mat bgr = to_bgr(frame);
  impl_->writer.write(bgr(cv::Rect(0, 0, impl_->width, impl_->height)));
  ++frames_;
}

}  // namespace ans::viz
