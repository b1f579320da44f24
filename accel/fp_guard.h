// Embree's BVH builder and traversal do IEEE arithmetic that may raise invalid, divide-by-zero
// or overflow (empty bounds, 1/0 for axis-parallel rays); that is harmless with exceptions
// masked, which is the default, but a host that enables traps (feenableexcept) would get a
// SIGFPE inside Embree (hard case 13). Every Embree call runs under this guard: it masks the
// SSE exceptions for its scope and restores the caller's MXCSR (flags included) after.
#pragma once

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

namespace mfrt::accel {

/// Masks SSE floating-point exceptions on the calling thread for its lifetime. Cheap (two
/// MXCSR accesses), so it is used per query. Embree's TBB build threads take the FP settings
/// of the calling thread's context, so masking here covers the build as well.
class FpExceptionMask {
 public:
#if defined(__SSE__) || defined(__x86_64__)
  FpExceptionMask() : m_saved(_mm_getcsr()) { _mm_setcsr(m_saved | _MM_MASK_MASK); }
  ~FpExceptionMask() { _mm_setcsr(m_saved); }

 private:
  unsigned m_saved;
#endif
  FpExceptionMask(const FpExceptionMask&) = delete;
  FpExceptionMask& operator=(const FpExceptionMask&) = delete;
};

}  // namespace mfrt::accel
