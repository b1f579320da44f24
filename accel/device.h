// The Embree device, created once per process user (a scene or a test) and shared by
// the geometry built on it. Embree types stay in accel/*.cpp; errors reported through
// Embree's device callback are kept and turned into exceptions at commit time.
#pragma once

#include <memory>
#include <string>

namespace mfrt::accel {

/// RAII Embree device. Thread-safe to share once constructed.
class Device {
 public:
  /// Throws mfrt::Error when Embree cannot create a device.
  Device();
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  /// Throws mfrt::Error carrying the last Embree error, if one was reported. Call after
  /// building geometry (commit time), never per ray.
  void checkErrors(const std::string& context) const;

  struct Impl;
  Impl& impl() const { return *m_impl; }

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::accel
