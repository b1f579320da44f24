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

  /// Composite a span of `length` world units whose extinction kappa and opacity-weighted
  /// colour (emission c kappa, Theorem 1: interpolate c~ and a, never c alone) vary linearly
  /// from sample `a` (front) to sample `b` (back), in the continuum limit of that model (eq. 18):
  ///   T_span = exp(-tau), tau = (kappa_a + kappa_b) length / 2 (trapezoid: exact for linear kappa)
  ///   C_span = int (c kappa)(s) T(s) ds = c_a kappa_a I_a + c_b kappa_b I_b,
  ///   I_a = int (1 - x) T ds, I_b = int x T ds (x = s / length),
  /// by 3-point Gauss-Legendre on sub-spans (more as tau grows), then scaled so the weights sum
  /// to exactly 1 - T_span (= int kappa T ds): a constant colour gives c (1 - T_span), which is
  /// eq. (27)'s c~ g_m(a) = c_eff f_m(a) for the whole span, and linear media are exact to the
  /// quadrature (~1e-10 per span). A transparent end (kappa = 0) lends no colour, as with
  /// opacity-weighted interpolation. Infinite extinction falls back to the two half-spans
  /// (the first opaque half is exact); NaN or negative extinction counts as 0.
  void compositeLinearSpan(const OpticalSample& a, const OpticalSample& b, double length) {
    if (!(length > 0.0)) return;
    const double ka = a.extinction > 0.0 ? a.extinction : 0.0;
    const double kb = b.extinction > 0.0 ? b.extinction : 0.0;
    if (std::isinf(ka) || std::isinf(kb)) {
      composite(a, 0.5 * length);
      composite(b, 0.5 * length);
      return;
    }
    const double tau = 0.5 * (ka + kb) * length;
    if (!(tau > 0.0)) return;
    const double k0 = ka * length, dk = (kb - ka) * length;  // optical depth K(x) = k0 x + dk x^2 / 2
    constexpr double kNode = 0.7745966692414834;  // sqrt(3/5)
    constexpr double kW[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
    double ia = 0.0, ib = 0.0;
    // Thin spans (most of a sparse volume): exp(-K) by its Taylor series, error
    // K^4/24 < 3e-7 relative in a weight split that is normalised exactly below.
    const auto transparencyAt = [tau](double K) {
      return tau < 0.05 ? 1.0 - K * (1.0 - K * (0.5 - K * (1.0 / 6.0))) : std::exp(-K);
    };
    if (tau <= 2.0) {
      // One part (the common case), nodes folded at compile time: the same doubles as the
      // general loop below computes for parts = 1, so the same bits, without its overhead.
      constexpr double kX[3] = {0.5 * (1.0 - kNode), 0.5, 0.5 * (1.0 + kNode)};
      for (int i = 0; i < 3; ++i) {
        const double t = transparencyAt(k0 * kX[i] + 0.5 * dk * kX[i] * kX[i]);
        ia += kW[i] * (1.0 - kX[i]) * t;
        ib += kW[i] * kX[i] * t;
      }
    } else {
      const int parts = tau >= 16.0 ? 8 : int(std::ceil(0.5 * tau));
      for (int p = 0; p < parts; ++p)
        for (int i = 0; i < 3; ++i) {
          const double x = (p + 0.5 * (1.0 + (i - 1) * kNode)) / parts;
          const double t = transparencyAt(k0 * x + 0.5 * dk * x * x);
          ia += kW[i] * (1.0 - x) * t;
          ib += kW[i] * x * t;
        }
    }
    const double wa = ka * ia, wb = kb * ib;  // emission weights (common factor length/parts)
    const double opacity = -std::expm1(-tau);  // exact 1 - T_span, also for thin spans
    const double norm = opacity / (wa + wb);
    m_color += (DVec3(a.color) * (wa * norm) + DVec3(b.color) * (wb * norm)) * m_transparency;
    m_transparency *= std::exp(-tau);
    m_logTransparency -= tau;
  }

  /// Composite an already integrated stretch of ray behind what is accumulated (the "over"
  /// operator): premultiplied colour `color` and transparency `transparency` in [0, 1].
  void compositeSegment(const DVec3& color, double transparency) {
    m_color += color * m_transparency;
    m_transparency *= transparency;
    m_logTransparency += std::log(transparency);  // log(0) = -inf keeps T exactly 0
  }

  /// The same for a stretch given by its optical depth: transparency exp(logT), logT <= 0
  /// (the packet kernel's packets, volume/packet_march.h; ln T stays exact in the sum).
  void compositeSegmentLog(const DVec3& color, double logT) {
    m_color += color * m_transparency;
    m_transparency *= std::exp(logT);
    m_logTransparency += logT;
  }

  /// Start a new ray: C = 0, T = 1.
  void reset() { *this = FrontToBack{}; }

  /// The accumulator as it stood after a front part of the ray: continuing from it composites
  /// exactly (to the bit) as continuing the accumulator that marched the front part
  /// (data-parallel bricks marched front to back in turn, tools/mpi_render.cpp).
  static FrontToBack resumed(const DVec3& color, double transparency, double logTransparency) {
    FrontToBack acc;
    acc.m_color = color;
    acc.m_transparency = transparency;
    acc.m_logTransparency = logTransparency;
    return acc;
  }

  /// Premultiplied accumulated colour C (eq. 3).
  const DVec3& color() const { return m_color; }
  /// Accumulated transparency T in [0, 1] (eq. 2).
  double transparency() const { return m_transparency; }
  /// T < cutoff: the marcher's early-termination test.
  bool transparencyBelow(double cutoff) const { return m_transparency < cutoff; }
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
