// Private to accel/*.cpp: the Embree handles behind Device.
#pragma once

#include <embree3/rtcore.h>

#include <mutex>
#include <string>

#include "accel/device.h"

namespace mfrt::accel {

struct Device::Impl {
  RTCDevice device = nullptr;
  mutable std::mutex errorMutex;
  mutable std::string lastError;  // set by the error callback
};

}  // namespace mfrt::accel
