#include "server/render/frame_batch.h"

namespace ans::render {

void FrameBatch::resize(size_t n, const CameraConfig& camera) {
  if (n == n_ && camera.width == width_ && camera.height == height_ && camera.material_ids == material_ids_) return;
  n_ = n;
  width_ = camera.width;
  height_ = camera.height;
  material_ids_ = camera.material_ids;
  rgb_.resize(n_ * pixels() * 3);
  depth_.resize(n_ * pixels());
  material_.resize(material_ids_ ? n_ * pixels() : 0);
}

std::span<uint16_t> FrameBatch::material_id(size_t i) {
  if (!material_ids_) return {};
  return {material_.data() + i * pixels(), pixels()};
}

std::span<const uint16_t> FrameBatch::material_id(size_t i) const {
  if (!material_ids_) return {};
  return {material_.data() + i * pixels(), pixels()};
}

}  // namespace ans::render
