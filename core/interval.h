// A closed interval of the ray parameter, like Ray Tracing in One Weekend's
// `interval`: a small value type with named operations, all constexpr.
#pragma once

#include <algorithm>
#include <limits>

namespace mfrt::core {

/// [tNear, tFar] along a ray, in the ray's parameter (world units for unit directions).
struct Interval {
  double tNear = std::numeric_limits<double>::infinity();
  double tFar = -std::numeric_limits<double>::infinity();

  constexpr bool empty() const { return !(tNear <= tFar); }
  constexpr double length() const { return empty() ? 0.0 : tFar - tNear; }
  constexpr bool contains(double t) const { return tNear <= t && t <= tFar; }
  /// The part of this interval below `t` (used to clip at a surface hit).
  constexpr Interval clippedAbove(double t) const { return {tNear, std::min(tFar, t)}; }
  constexpr Interval intersect(const Interval& o) const {
    return {std::max(tNear, o.tNear), std::min(tFar, o.tFar)};
  }
};

}  // namespace mfrt::core
