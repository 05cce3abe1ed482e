#include "server/render/render_device.h"

#include <mutex>
#include <string>

#include "common/error.h"
#include "common/log.h"

namespace ans::render {
namespace {

const char* error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

void on_error(void*, RTCError code, const char* message) {
  log::error("render", "embree: ", error_name(code), ": ", message ? message : "");
}

}  // namespace

RenderDevice::RenderDevice() {
  device_ = rtcNewDevice("verbose=0");
  if (!device_) throw Error(std::string("render: cannot create the Embree device: ") + error_name(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(device_, on_error, nullptr);
}

RenderDevice::~RenderDevice() { rtcReleaseDevice(device_); }

std::shared_ptr<RenderDevice> RenderDevice::instance() {
  // Held weakly: the device lives as long as some scene (or caller) uses it, and is recreated after that.
  static std::mutex mutex;
  static std::weak_ptr<RenderDevice> current;
  std::lock_guard lock(mutex);
  auto device = current.lock();
  if (!device) {
    device = std::shared_ptr<RenderDevice>(new RenderDevice());
    current = device;
  }
  return device;
}

void RenderDevice::check(const char* what) const {
  const RTCError e = rtcGetDeviceError(device_);
  if (e != RTC_ERROR_NONE) throw Error(std::string(what) + ": embree error: " + error_name(e));
}

}  // namespace ans::render
