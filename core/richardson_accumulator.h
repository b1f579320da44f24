// The `error` AOV's accumulator (issue 20): an a-posteriori estimate of a ray's error from the
// samples its march took anyway. Every leaf span is composited twice: as marched (`fine`, the
// ray's result) and with each two consecutive leaves of an interval merged into one leaf
// through their outer samples (`coarse`, twice the span). The linear-span model's error falls
// as the square of the span for a smooth medium (trapezoid in extinction, eq. 18), so
// fine - C = (coarse - fine) / 3 to leading order (Richardson), and
//   error estimate = max over R, G, B, A of |coarse - fine| / 3
// estimates the fine result's error against the continuum limit, per channel of premultiplied
// RGBA, signs and cancellations along the ray included. Because the kinks of the trilinear
// interpolant between voxels fall at random phases of the step, that estimate is noisy; the
// AOV also keeps the unsigned sum of each pair's own estimate, and takes the larger of twice
// the first and a quarter of the second (errorEstimate()). A drop-in for FrontToBack in
// core::march (the same interface), with endInterval() called after each interval so that no
// merged leaf spans a gap between intervals.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/front_to_back.h"
#include "core/optical_sample.h"

namespace mfrt::core {

class RichardsonAccumulator {
 public:
  /// A leaf span (as FrontToBack::compositeLinearSpan); merged with the previous one into
  /// the coarse result when it continues it.
  void compositeLinearSpan(const OpticalSample& a, const OpticalSample& b, double length) {
    m_frontBefore = m_fine.transparency();
    m_fine.compositeLinearSpan(a, b, length);
    if (!(length > 0.0)) return;
    if (m_pending) {
      m_coarse.compositeLinearSpan(m_pendingStart, b, m_pendingLength + length);
      // The pair alone, fine and merged, from T = 1: its own difference, weighted by the
      // transparency in front of it, summed without sign over the ray.
      FrontToBack fine, coarse;
      fine.compositeLinearSpan(m_pendingStart, m_pendingEnd, m_pendingLength);
      fine.compositeLinearSpan(a, b, length);
      coarse.compositeLinearSpan(m_pendingStart, b, m_pendingLength + length);
      double d = 0.0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(fine.color()[c] - coarse.color()[c]));
      m_absolute += m_frontOfPair * (d + std::abs(fine.transparency() - coarse.transparency()));
      m_pending = false;
    } else {
      m_frontOfPair = m_frontBefore;  // T in front of the pair's first leaf
      m_pendingStart = a;
      m_pendingEnd = b;
      m_pendingLength = length;
      m_pending = true;
    }
  }

  /// A sample held over `length` (Riemann quadrature, opaque surfaces): the same in both.
  void composite(const OpticalSample& s, double length) {
    endInterval();
    m_fine.composite(s, length);
    m_coarse.composite(s, length);
  }

  /// A whole segment (a semi-transparent surface, a reference interval): the same in both.
  void compositeSegment(const DVec3& color, double transparency) {
    endInterval();
    m_fine.compositeSegment(color, transparency);
    m_coarse.compositeSegment(color, transparency);
  }

  /// An unpaired last leaf of an interval goes to the coarse result as it is.
  void endInterval() {
    if (!m_pending) return;
    m_coarse.compositeLinearSpan(m_pendingStart, m_pendingEnd, m_pendingLength);
    m_pending = false;
  }

  bool transparencyBelow(double cutoff) const { return m_fine.transparencyBelow(cutoff); }
  double transparency() const { return m_fine.transparency(); }
  double logTransparency() const { return m_fine.logTransparency(); }
  const DVec3& color() const { return m_fine.color(); }
  const FrontToBack& fine() const { return m_fine; }

  /// Richardson's estimate R of the ray's error: max over premultiplied R, G, B and A = 1 - T
  /// of |coarse - fine| / 3 (endInterval first). Asymptotically exact where the model's error
  /// falls as step^2 (smooth extinction), and it cancels along the ray as the error does.
  double richardsonEstimate() {
    endInterval();
    double e = std::abs(m_coarse.transparency() - m_fine.transparency());
    for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(m_coarse.color()[c] - m_fine.color()[c]));
    return e / 3.0;
  }
  /// The unsigned sum S of each leaf pair's own Richardson estimate, weighted by T in front of
  /// it: (largest colour difference + T difference) / 3 of the pair merged against as two,
  /// from T = 1. Never cancels, so it is far above the error where the pairs' errors cancel.
  double summedEstimate() const { return m_absolute / 3.0; }

  /// The error AOV: max(2 R, S / 4). Measured against the continuum on the study scenes
  /// (docs/accuracy.md, "The error AOV"): R alone is about the true error in the median but
  /// below it in 46 % of the pixels (the kinks of the trilinear interpolant between voxels
  /// fall at random phases of the step, which makes R noisy); S is 10-30x the true error.
  double errorEstimate() {
    return std::max(kRichardsonFactor * richardsonEstimate(), kSummedFraction * summedEstimate());
  }
  static constexpr double kRichardsonFactor = 2.0;
  static constexpr double kSummedFraction = 0.25;

 private:
  FrontToBack m_fine, m_coarse;
  bool m_pending = false;
  OpticalSample m_pendingStart, m_pendingEnd;
  double m_pendingLength = 0.0;
  double m_frontBefore = 1.0, m_frontOfPair = 1.0, m_absolute = 0.0;
};

}  // namespace mfrt::core
