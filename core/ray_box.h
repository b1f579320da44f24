// Slab test of a ray against an axis-aligned box. Shared by the Embree region geometry
// (accel/) and by tests; written so that axis-parallel rays (direction component +0 or
// -0) and origins exactly on a slab plane give the right answer without 0*inf NaNs.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/interval.h"
#include "core/ray.h"

namespace mfrt::core {

/// Parameter interval where `ray` is inside `box` (closed), intersected with [tMin, tMax].
/// Empty when it misses. Both in world units along the unit-direction ray.
inline Interval intersectBox(const Ray& ray, const Box3& box, double tMin, double tMax) {
  double t0 = tMin, t1 = tMax;
  for (int axis = 0; axis < 3; ++axis) {
    const double o = ray.origin[axis], d = ray.direction[axis];
    const double lo = box.lower[axis], hi = box.upper[axis];
    if (d == 0.0) {
      // Parallel to this slab: inside for all t or for none (no division, no NaN).
      if (o < lo || o > hi) return {};
      continue;
    }
    const double inv = 1.0 / d;
    double tl = (lo - o) * inv, th = (hi - o) * inv;
    if (tl > th) std::swap(tl, th);
    t0 = std::max(t0, tl);
    t1 = std::min(t1, th);
    if (t0 > t1) return {};
  }
  return {t0, t1};
}

}  // namespace mfrt::core
