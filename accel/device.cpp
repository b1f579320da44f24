// Embree device creation with the error callback registered immediately (as Embree's
// tutorials/minimal does), so no error code is ever ignored.
#include "accel/device.h"

#include "accel/embree_impl.h"
#include "core/errors.h"

#include <cstdlib>

namespace mfrt::accel {
namespace {

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognised";
}

void onEmbreeError(void* user, RTCError code, const char* message) {
  auto* impl = static_cast<Device::Impl*>(user);
  std::lock_guard<std::mutex> lock(impl->errorMutex);
  impl->lastError = std::string("Embree error (") + errorName(code) + "): " +
                    (message ? message : "");
}

}  // namespace

std::string Device::requestedIsa() {
  const char* value = std::getenv("MFRT_EMBREE_ISA");
  if (!value || !*value) return "";
  const std::string isa(value);
  for (const char* known : {"sse4.2", "avx", "avx2", "avx512"})
    if (isa == known) return isa;
  throw Error("MFRT_EMBREE_ISA=" + isa + ": expected one of sse4.2, avx, avx2, avx512");
}

Device::Device() : m_impl(std::make_unique<Impl>()) {
  // Robust traversal is chosen per scene; threads come from TBB's arena. max_isa (not isa)
  // intersects the cap with what the CPU has, so a cap above the CPU never selects kernels
  // it cannot run.
  const std::string isa = requestedIsa();
  const std::string config = isa.empty() ? "" : "max_isa=" + isa;
  m_impl->device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!m_impl->device)
    throw Error(std::string("cannot create Embree device: ") + errorName(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(m_impl->device, onEmbreeError, m_impl.get());
}

Device::~Device() {
  if (m_impl && m_impl->device) rtcReleaseDevice(m_impl->device);
}

int Device::nativePacketWidth() const {
  if (rtcGetDeviceProperty(m_impl->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED)) return 16;
  if (rtcGetDeviceProperty(m_impl->device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED)) return 8;
  return 4;
}

void Device::checkErrors(const std::string& context) const {
  std::lock_guard<std::mutex> lock(m_impl->errorMutex);
  if (!m_impl->lastError.empty()) {
    const std::string message = context + ": " + m_impl->lastError;
    m_impl->lastError.clear();
    throw Error(message);
  }
}

}  // namespace mfrt::accel
