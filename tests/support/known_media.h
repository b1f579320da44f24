// Media along one ray with known integrals, for the marcher's tests: extinction as closed-form
// functions of t with a constant colour, so T = exp(-tau) and C = c (1 - T) exactly (eq. 27).
#pragma once

#include <cmath>

#include "core/interval.h"
#include "core/math.h"
#include "core/optical_sample.h"

namespace mfrt::core {

constexpr double kSqrtPi = 1.7724538509055160273;

/// kappa(t) = peak exp(-((t - centre) / width)^2), constant colour c: T = exp(-tau) with
/// tau = peak width sqrt(pi) / 2 (erf(...) - erf(...)), C = c (1 - T) (eq. 27 for a ray).
struct GaussianBump {
  double centre = 2.3, width = 0.35, peak = 3.0;
  Vec3 color{0.9f, 0.5f, 0.2f};
  OpticalSample operator()(double t) const {
    const double x = (t - centre) / width;
    return {color, peak * std::exp(-x * x)};
  }
  double transparency(const Interval& i) const {
    const double tau = peak * width * 0.5 * kSqrtPi *
                       (std::erf((i.tFar - centre) / width) - std::erf((i.tNear - centre) / width));
    return std::exp(-tau);
  }
};

/// kappa(t) = a + b sin(w t) >= 0, colour constant: tau in closed form.
struct Waves {
  double a = 0.8, b = 0.7, w = 5.0;
  Vec3 color{0.3f, 0.8f, 0.6f};
  OpticalSample operator()(double t) const { return {color, a + b * std::sin(w * t)}; }
  double transparency(const Interval& i) const {
    const double tau = a * (i.tFar - i.tNear) - b / w * (std::cos(w * i.tFar) - std::cos(w * i.tNear));
    return std::exp(-tau);
  }
};

}  // namespace mfrt::core
