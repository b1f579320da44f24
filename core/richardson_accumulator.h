// The `error` AOV's accumulator (issue 20): an a-posteriori estimate of a ray's error against
// the continuum limit. Every leaf span is composited three ways:
//   fine    as marched (the ray's result, to the bit);
//   finer   as its two halves, through one more sample at its midpoint (core::march hands it
//           over: kSamplesLeafMidpoints), so the AOV costs about one extra sample per leaf;
//   coarse  with each two consecutive leaves of an interval merged into one leaf through
//           their outer samples (twice the span).
// The linear-span model's error falls as the square of the span for a smooth medium (trapezoid
// in extinction, eq. 18): fine - C = 4/3 (finer - fine) and (coarse - fine) / 3 to leading
// order (Richardson, from either side). The finer side is the reliable one: its difference is
// the fine error less the finer error, a quarter of it, so it stays near 3/4 of the fine error
// wherever the kinks of the trilinear interpolant between voxels fall within the step; the
// coarse side's is the coarse error less the fine one, and the coarse error scatters with those
// kinks. The AOV, per channel of premultiplied RGBA (signs and cancellations along the ray
// included), is max(2 |finer - fine|, |coarse - fine| / 3): measured on the study scenes
// (docs/accuracy.md) at or above the true error in 97-99 % of the pixels, at 1.8-2.9x it in
// the median. A drop-in for FrontToBack in core::march (the same interface), with
// endInterval() called after each interval so that no merged leaf spans a gap between intervals.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/front_to_back.h"
#include "core/optical_sample.h"

namespace mfrt::core {

class RichardsonAccumulator {
 public:
  /// core::march samples each leaf's midpoint for this accumulator (the finer result).
  static constexpr bool kSamplesLeafMidpoints = true;

  /// A leaf span and its midpoint's sample: the two halves go to the finer result.
  void compositeLinearSpan(const OpticalSample& a, const OpticalSample& mid, const OpticalSample& b,
                           double length) {
    compositeFineAndCoarse(a, b, length);
    m_finer.compositeLinearSpan(a, mid, 0.5 * length);
    m_finer.compositeLinearSpan(mid, b, 0.5 * length);
  }

  /// A leaf span too short to halve (its midpoint is one of its ends): the same in finer.
  void compositeLinearSpan(const OpticalSample& a, const OpticalSample& b, double length) {
    compositeFineAndCoarse(a, b, length);
    m_finer.compositeLinearSpan(a, b, length);
  }

  /// A sample held over `length` (Riemann quadrature, opaque surfaces): the same in all three.
  void composite(const OpticalSample& s, double length) {
    endInterval();
    m_fine.composite(s, length);
    m_finer.composite(s, length);
    m_coarse.composite(s, length);
  }

  /// A whole segment (a semi-transparent surface, a reference interval): the same in all three.
  void compositeSegment(const DVec3& color, double transparency) {
    endInterval();
    m_fine.compositeSegment(color, transparency);
    m_finer.compositeSegment(color, transparency);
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

  /// |finer - fine|, the largest of premultiplied R, G, B and A = 1 - T: 3/4 of the fine
  /// result's error to leading order where the model's error falls as step^2.
  double halvingDifference() const { return largestDifference(m_finer, m_fine); }

  /// Richardson's estimate from the coarse side, |coarse - fine| / 3 (endInterval first).
  double richardsonEstimate() {
    endInterval();
    return largestDifference(m_coarse, m_fine) / 3.0;
  }

  /// The error AOV: max(2 |finer - fine|, |coarse - fine| / 3). The factor 2 on the finer
  /// side (asymptotically 1.5x the error) covers the pixels where the finer error is not yet a
  /// quarter of the fine one; the coarse side catches the few where the two nearly agree by
  /// chance (a kink between the halves that the midpoint also missed).
  double errorEstimate() {
    return std::max(kHalvingFactor * halvingDifference(), richardsonEstimate());
  }
  static constexpr double kHalvingFactor = 2.0;

 private:
  void compositeFineAndCoarse(const OpticalSample& a, const OpticalSample& b, double length) {
    m_fine.compositeLinearSpan(a, b, length);
    if (!(length > 0.0)) return;
    if (m_pending) {
      m_coarse.compositeLinearSpan(m_pendingStart, b, m_pendingLength + length);
      m_pending = false;
    } else {
      m_pendingStart = a;
      m_pendingEnd = b;
      m_pendingLength = length;
      m_pending = true;
    }
  }

  static double largestDifference(const FrontToBack& x, const FrontToBack& y) {
    double e = std::abs(x.transparency() - y.transparency());
    for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(x.color()[c] - y.color()[c]));
    return e;
  }

  FrontToBack m_fine, m_finer, m_coarse;
  bool m_pending = false;
  OpticalSample m_pendingStart, m_pendingEnd;
  double m_pendingLength = 0.0;
};

}  // namespace mfrt::core
