#pragma once
// Batched ray-cast rendering: one call renders the views of many agents, possibly in different scenes, into one
// FrameBatch. Work is split over (view x 4x4 tile) on a persistent TBB arena owned by the renderer (threads are
// created once; FTZ/DAZ is set on every render thread); each tile is one 16-ray Embree packet.
//
// Shading is deterministic (the same views give byte-identical frames, whatever the batch or thread count):
//   albedo = material base colour x vertex colour (barycentric) x texture (bilinear, wrap repeat)
//   rgb    = albedo x (kAmbient + kHeadlight x |cos(angle between ray and surface normal)|)
// so surfaces facing the camera are brighter than grazing ones (walls stand out from the floor). See
// docs/RENDERER.md. No Embree or TBB include here: the implementation is behind a pimpl.
#include <memory>
#include <span>

#include "server/render/camera.h"
#include "server/render/frame_batch.h"
#include "server/render/render_scene.h"

namespace ans::render {

inline constexpr float kAmbient = 0.35f;
inline constexpr float kHeadlight = 0.65f;

class Renderer {
 public:
  // threads: size of the render pool including the calling thread; 0 = all hardware threads.
  // Throws ans::Error on a bad camera config or thread count.
  explicit Renderer(const CameraConfig& camera, int threads = 0);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const CameraConfig& camera() const;
  int threads() const;

  // Renders views[i] into out's slot i (out is resized to views.size() if needed). Thread-safe; callers from
  // several threads share the pool. Throws ans::Error if a view has no scene.
  void render(std::span<const View> views, FrameBatch& out) const;

  // The benchmark baseline: the same primary rays on the same pool, depth only (no shading, no colour, no material
  // ids written). out.depth matches render()'s depth exactly.
  void render_depth_only(std::span<const View> views, FrameBatch& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::render
