#pragma once
// RGB8 pictures and MJPG video for results (OpenCV stays inside the .cpp files).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

namespace ans::viz {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

// Row-major, top row first, 3 bytes per pixel (R, G, B).
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;

  Image() = default;
  Image(int w, int h, Rgb fill = {255, 255, 255});
  Rgb at(int x, int y) const {
    const uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, Rgb c) {
    uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
};

void write_png(const std::filesystem::path& path, const Image& image);  // creates parent folders
Image read_png(const std::filesystem::path& path);                     // for tests and tools

// Images side by side, vertically centred on a white background.
Image hconcat(const Image& left, const Image& right);
// Nearest-neighbour resize to the given height (keeps aspect).
Image resize_to_height(const Image& image, int height);

// MJPG .avi writer; every frame must have the first frame's size.
class VideoWriter {
 public:
  VideoWriter(const std::filesystem::path& path, double fps);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  void write(const Image& frame);
  int frames() const { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
  double fps_;
  int frames_ = 0;
};

}  // namespace ans::viz
