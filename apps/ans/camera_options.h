#pragma once
// `--camera-height` / `--hfov`: the simulated camera, to match a real robot's (the paper's real-world transfer
// matched the LoCoBot's camera height and field of view). Server, explore and the benchmarks take them; a server
// publishes its camera in ServerStatus and its workers and eval clients project depth with it. Images stay
// 128 x 128 (the wire's frame, kImageSide). Header-only.
#include <CLI/CLI.hpp>

#include "server/render/camera.h"

namespace ans::cli {

struct CameraOptions {
  double height_m = render::CameraConfig{}.height_m;
  double hfov_deg = render::CameraConfig{}.hfov_deg;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--camera-height", height_m, "camera optical centre above the floor, metres")
        ->capture_default_str();
    cmd.add_option("--hfov", hfov_deg, "camera horizontal field of view, degrees")->capture_default_str();
  }
  // Into a camera config; validates (a named error for a bad value).
  void apply(render::CameraConfig& c) const {
    c.height_m = height_m;
    c.hfov_deg = hfov_deg;
    c.validate();
  }
  bool is_default() const {
    const render::CameraConfig d;
    return height_m == d.height_m && hfov_deg == d.hfov_deg;
  }
};

}  // namespace ans::cli
