#pragma once
// The process-wide Embree device (internal: only render .cpp files include Embree). One RTCDevice per process, so
// every scene shares Embree's thread pool and memory settings; scenes keep it alive through a shared_ptr.
#include <embree3/rtcore.h>
#include <memory>

namespace ans::render {

class RenderDevice {
 public:
  // The one device of this process, created on first use (thread-safe).
  static std::shared_ptr<RenderDevice> instance();
  ~RenderDevice();
  RenderDevice(const RenderDevice&) = delete;
  RenderDevice& operator=(const RenderDevice&) = delete;

  RTCDevice handle() const { return device_; }
  // Throws ans::Error("<what>: embree error ...") when the device holds an error since the last check.
  void check(const char* what) const;

 private:
  RenderDevice();
  RTCDevice device_ = nullptr;
};

}  // namespace ans::render
