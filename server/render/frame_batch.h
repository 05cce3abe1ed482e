#pragma once
// The output of one batched render call: contiguous buffers for N views, ready to hand to a network or a DDS
// message without copies. Reused across calls: resize() reallocates only when N or the camera changes, so
// steady-state rendering allocates nothing.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "server/render/camera.h"

namespace ans::render {

class FrameBatch {
 public:
  // Makes room for n views of `camera`; a no-op when nothing changed. Contents are unspecified after a change.
  void resize(size_t n, const CameraConfig& camera);

  size_t size() const { return n_; }
  int width() const { return width_; }
  int height() const { return height_; }
  size_t pixels() const { return static_cast<size_t>(width_) * height_; }
  bool has_material_ids() const { return material_ids_; }

  // One view: rgb [H][W][3] uint8, depth [H][W] float metres (0 = no return), material id [H][W] uint16
  // (material index + 1, 0 = nothing hit; empty unless CameraConfig::material_ids).
  std::span<uint8_t> rgb(size_t i) { return {rgb_.data() + i * pixels() * 3, pixels() * 3}; }
  std::span<const uint8_t> rgb(size_t i) const { return {rgb_.data() + i * pixels() * 3, pixels() * 3}; }
  std::span<float> depth(size_t i) { return {depth_.data() + i * pixels(), pixels()}; }
  std::span<const float> depth(size_t i) const { return {depth_.data() + i * pixels(), pixels()}; }
  std::span<uint16_t> material_id(size_t i);
  std::span<const uint16_t> material_id(size_t i) const;

  // The whole batch: rgb [N][H][W][3], depth [N][H][W], material id [N][H][W].
  std::span<uint8_t> rgb_all() { return {rgb_.data(), n_ * pixels() * 3}; }
  std::span<const uint8_t> rgb_all() const { return {rgb_.data(), n_ * pixels() * 3}; }
  std::span<float> depth_all() { return {depth_.data(), n_ * pixels()}; }
  std::span<const float> depth_all() const { return {depth_.data(), n_ * pixels()}; }
  std::span<const uint16_t> material_id_all() const { return {material_.data(), material_ids_ ? n_ * pixels() : 0}; }

 private:
  size_t n_ = 0;
  int width_ = 0, height_ = 0;
  bool material_ids_ = false;
  std::vector<uint8_t> rgb_;
  std::vector<float> depth_;
  std::vector<uint16_t> material_;
};

}  // namespace ans::render
