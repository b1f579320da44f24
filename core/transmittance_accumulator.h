// What a shadow ray needs of a march: the transparency T alone. The same spans as
// FrontToBack (core/front_to_back.h) with the same clamps, but only their optical depth
// tau is summed, and T = exp(-sum tau) is taken once at the end (eq. 17-18: ln T is the sum),
// so a shadow sample costs no colour quadrature, no division and no exp per span.
// T equals FrontToBack's product of per-span exp(-tau) up to rounding (a few ulps of T).
#pragma once

#include <cmath>
#include <limits>

#include "core/optical_sample.h"

namespace mfrt::core {

/// Optical depth along one ray; drop-in for FrontToBack in core::march. A value type, one
/// per ray and thread.
class TransmittanceAccumulator {
 public:

  /// As FrontToBack::composite: sample `s` held over `length` world units.
  void composite(const OpticalSample& s, double length) {
    if (!(length > 0.0)) return;
    const double tau = s.extinction * length;
    if (tau > 0.0) m_depth += tau;  // 0, negative and NaN absorb nothing, as in FrontToBack
  }

  /// As FrontToBack::compositeLinearSpan: extinction linear between the end samples, so the
  /// trapezoid gives the span's optical depth exactly; an infinite end makes T = 0.
  void compositeLinearSpan(const OpticalSample& a, const OpticalSample& b, double length) {
    if (!(length > 0.0)) return;
    const double ka = a.extinction > 0.0 ? a.extinction : 0.0;
    const double kb = b.extinction > 0.0 ? b.extinction : 0.0;
    const double tau = 0.5 * (ka + kb) * length;
    if (tau > 0.0) m_depth += tau;
  }

  /// T < cutoff, as the optical depth beyond -ln(cutoff); the logarithm is taken once per
  /// cutoff (a march passes the same one every time).
  bool transparencyBelow(double cutoff) {
    if (cutoff != m_cutoff) {
      m_cutoff = cutoff;
      m_depthLimit = cutoff > 0.0 ? -std::log(cutoff) : std::numeric_limits<double>::infinity();
    }
    return m_depth > m_depthLimit;
  }

  /// Adds a segment's optical depth (the packet kernel's sum over a packet of spans).
  void addOpticalDepth(double tau) {
    if (tau > 0.0) m_depth += tau;
  }

  /// Accumulated optical depth, sum of tau (>= 0, may be +inf).
  double opticalDepth() const { return m_depth; }
  /// T = exp(-optical depth), in [0, 1].
  double transparency() const { return std::exp(-m_depth); }

 private:
  double m_depth = 0.0;
  double m_cutoff = 0.0;  // the cutoff m_depthLimit belongs to; 0 never terminates
  double m_depthLimit = std::numeric_limits<double>::infinity();
};

}  // namespace mfrt::core
