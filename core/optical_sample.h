// What the volume hands the compositor at one point of a ray. Opacity is carried as an
// extinction coefficient kappa = -ln t per world unit, so that alpha-per-reference-length
// scenes and physically based extinction scenes meet in one representation, and so that
// t close to 1 (kappa tiny) or t = 0 (kappa = +inf) lose no precision (eq. 17-18).
#pragma once

#include <cmath>
#include <limits>

#include "core/math.h"

namespace mfrt::core {

/// One sample's optics: effective (not premultiplied) colour, eq. (25), and extinction.
struct OpticalSample {
  Vec3 color{0.0f};    ///< effective colour <c~>/<a>, eq. (25); 0 where transparent
  double extinction = 0.0;  ///< kappa >= 0 per world unit; +inf for fully opaque
};

/// Extinction of an opacity `a` defined per reference length `unit` (world units):
/// kappa = -ln(1 - a) / unit, via log1p so a near 0 keeps its precision.
inline double extinctionFromOpacity(double a, double unit) {
  if (!(a > 0.0)) return 0.0;  // also maps NaN to transparent
  if (a >= 1.0) return std::numeric_limits<double>::infinity();
  return -std::log1p(-a) / unit;
}

}  // namespace mfrt::core
