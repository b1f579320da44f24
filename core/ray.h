// A ray in world space with a unit direction, so the ray parameter t is a world length
// and step sizes and opacity units mean the same thing everywhere along it.
#pragma once

#include "core/math.h"

namespace mfrt::core {

/// Largest |coordinate| of a ray origin (world units) that mfrt hands to Embree: 2^60, below
/// Embree's FLT_LARGE (1.8e18), beyond which Embree asserts on the ray and aborts the process.
/// The scene camera and host rays (scenes/host_rays.cpp) are both checked against it.
constexpr double kMaxRayOrigin = 0x1p60;

/// Ray in world space; `direction` is unit length (the camera guarantees it).
struct Ray {
  DVec3 origin{0.0};
  DVec3 direction{0.0, 0.0, 1.0};

  constexpr DVec3 at(double t) const { return origin + t * direction; }
};

}  // namespace mfrt::core
