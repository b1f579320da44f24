// The front-to-back compositor of eq. (2-3), fed with samples held over a length of ray rather
// than with ready-made opacities, so the alpha correction of eq. (21)/(27) happens in exactly one
// place. It accumulates in double, and carries ln T next to T: T underflows float after a few
// hundred dense samples, and ln T is what eq. (17-18) sums.
#pragma once

#include <cmath>

#include "core/math.h"
#include "core/optical_sample.h"

namespace mfrt::core {

/// Accumulated premultiplied colour C, transparency T and ln T along one ray (eq. 2-3).
/// A value type: one per ray and thread, not thread-safe to share.
class FrontToBack {
 public:
  /// Composite sample `s` held over `length` world units (length >= 0).
  void composite(const OpticalSample& s, double length) {
    // kappa = inf with length = 0 is an empty segment, not an opaque one: skip before inf * 0.
    if (!(length > 0.0)) return;
    compositeLog(DVec3(s.color), -s.extinction * length);
  }

  /// Composite a segment of effective colour `color` (eq. 25) and transparency exp(logT), logT <= 0.
  void compositeLog(const DVec3& color, double logT) {
    // Segments that would not absorb (logT = 0), would amplify (logT > 0) or are NaN are no-ops,
    // so a NaN extinction from a decoder cannot poison T.
    if (!(logT < 0.0)) return;
    // Segment opacity a_seg = 1 - t^m = f_m(a), eq. (21), with m the segment length in the
    // extinction's unit; -expm1 keeps it exact for thin segments and gives exactly 1 for logT = -inf.
    const double opacity = -std::expm1(logT);
    // eq. (27) and (3): C += <c~> g_m(<a>) T, and <c~> g_m(<a>) = c_eff <a> f_m(<a>)/<a> = c_eff f_m(<a>)
    // by eq. (25-26), so the premultiplied rescale is the effective colour times the corrected opacity.
    m_color += color * (opacity * m_transparency);
    m_transparency *= std::exp(logT);  // eq. (2): T' = T t; exp(-inf) = 0 makes T exactly 0
    m_logTransparency += logT;         // eq. (17): ln T = sum ln t
  }

  /// Composite an already integrated stretch of ray behind what is accumulated (the "over"
  /// operator): premultiplied colour `color` and transparency `transparency` in [0, 1].
  void compositeSegment(const DVec3& color, double transparency) {
    m_color += color * m_transparency;
    m_transparency *= transparency;
    m_logTransparency += std::log(transparency);  // log(0) = -inf keeps T exactly 0
  }

  /// Start a new ray: C = 0, T = 1.
  void reset() { *this = FrontToBack{}; }

  /// Premultiplied accumulated colour C (eq. 3).
  const DVec3& color() const { return m_color; }
  /// Accumulated transparency T in [0, 1] (eq. 2).
  double transparency() const { return m_transparency; }
  /// ln T <= 0, may be -inf; keeps precision where T underflows (eq. 17).
  double logTransparency() const { return m_logTransparency; }
  /// Accumulated opacity A = 1 - T, exact for thin media (eq. 2).
  double opacity() const { return -std::expm1(m_logTransparency); }

 private:
  DVec3 m_color{0.0};
  double m_transparency = 1.0;
  double m_logTransparency = 0.0;
};

}  // namespace mfrt::core
