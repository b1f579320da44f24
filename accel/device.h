// The Embree device, created once per process user (a scene or a test) and shared by
// the geometry built on it. Embree types stay in accel/*.cpp; errors reported through
// Embree's device callback are kept and turned into exceptions at commit time.
#pragma once

#include <memory>
#include <string>

namespace mfrt::accel {

/// RAII Embree device. Thread-safe to share once constructed.
///
/// Embree picks its kernels per CPU (SSE4.2, AVX, AVX2, AVX-512) and they round hit
/// distances differently. The environment variable MFRT_EMBREE_ISA (sse4.2, avx, avx2,
/// avx512) caps the ISA of every device the process creates, so a developer on one CPU can
/// reproduce another's results (the test suite runs its geometry tests once per ISA).
class Device {
 public:
  /// Throws mfrt::Error when Embree cannot create a device, or when MFRT_EMBREE_ISA names
  /// an ISA that is not one of the four above.
  Device();
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  /// Throws mfrt::Error carrying the last Embree error, if one was reported. Call after
  /// building geometry (commit time), never per ray.
  void checkErrors(const std::string& context) const;

  /// The ISA cap requested through MFRT_EMBREE_ISA ("" when unset). Throws mfrt::Error
  /// for an unknown name.
  static std::string requestedIsa();
  /// Widest ray packet Embree runs natively on this device: 16 (AVX-512), 8 (AVX, AVX2)
  /// or 4 (SSE); shows which ISA the device really uses.
  int nativePacketWidth() const;

  struct Impl;
  Impl& impl() const { return *m_impl; }

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mfrt::accel
