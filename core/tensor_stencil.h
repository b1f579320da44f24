// The neighbour rays of the tensor filter (section 6, eq. 29) for any camera, and the fixed-step
// march that samples them. The transverse coordinate is the image-plane (pixel) offset w of a
// neighbour ray from the pixel's centre ray; each neighbour is the camera's own ray through
// (x + w_x, y + w_y), o(w) + t d(w) with unit d(w), so the ray parameter t (the distance along
// the ray) is the common depth coordinate of the bundle. The 3x3 stencil samples the actual
// neighbour-ray points p_ij(t) = o_ij + t d_ij at each depth t of the grid: central differences
// in w then give d ln t / d(pixel) with the footprint's growth along a perspective ray (the
// divergence) included, and eq. (29) is evaluated with sigma in pixels. For an orthographic
// camera o_ij is a translate of o along the image-plane axes and d_ij = d: the parallel bundle
// of the paper. Derivation and what is neglected: docs/tensor_filter.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/camera.h"
#include "core/interval.h"
#include "core/ray.h"
#include "core/ray_marcher.h"
#include "core/tensor_filter.h"

namespace mfrt::core {

/// Nine rays of one pixel's stencil: rays[stencilIndex(i, j)] passes through image point
/// (x + i h, y + j h); rays[stencilIndex(0, 0)] is the pixel's centre ray itself, bit for bit.
struct TensorStencil {
  Ray rays[kStencilSize];
  double h = 0.0;  ///< stencil spacing, pixels (> 0): the unit of the jets' derivatives

  const Ray& centre() const { return rays[stencilIndex(0, 0)]; }
};

/// The stencil of `camera` around image point (x, y) pixels with spacing `h` pixels (> 0).
TensorStencil tensorStencil(const Camera& camera, double x, double y, double h);

/// Composites `interval` (ray parameter t, shared by the nine rays) into `tc`, decoding the nine
/// points o_ij + t d_ij at every grid position of `settings` (step, phaseOrigin; no along-ray
/// subdivision: maxSubdivisionDepth is ignored) with `sampleAt(const DVec3&) -> OpticalSample`.
/// Each span's end samples hold half the span (the marcher's dual cells). Stops early once
/// T(N) < settings.terminationTransparency; counts decoder calls in counters.samples.
template <class SampleAt>
void marchTensorStencil(SampleAt&& sampleAt, const TensorStencil& stencil,
                        const Interval& interval, const MarchSettings& settings,
                        TensorCompositor& tc, RayCounters& counters) {
  const double tNear = interval.tNear, tFar = interval.tFar, step = settings.step;
  if (!(tNear < tFar) || !std::isfinite(tNear) || !std::isfinite(tFar) || !(step > 0.0)) return;
  const double cutoff = settings.terminationTransparency;
  if (tc.neighbourhoodTransparency().transparency < cutoff) {
    counters.terminatedEarly = true;
    return;
  }
  const std::uint64_t maxSamples =
      static_cast<std::uint64_t>(std::max<std::int64_t>(settings.maxSamplesPerRay, 0));
  const auto sampleDepth = [&](double t, OpticalSample* out) {
    for (int k = 0; k < kStencilSize; ++k)
      out[k] = sampleAt(stencil.rays[k].origin + t * stencil.rays[k].direction);
    counters.samples += kStencilSize;
  };
  OpticalSample sa[kStencilSize], sb[kStencilSize];
  sampleDepth(tNear, sa);
  double a = tNear;
  const double kBegin = std::floor((tNear - settings.phaseOrigin) / step);
  std::uint64_t iterations = 0;
  for (double k = kBegin;; k += 1.0) {
    double b = settings.phaseOrigin + k * step;
    if (b <= a && ++iterations <= maxSamples) continue;  // before tNear, or t + step == t
    if (b <= a) {
      counters.degenerateStep = true;
      b = tFar;
    }
    if (b >= tFar || !(b < tFar) || counters.samples + 2 * kStencilSize > maxSamples) {
      if (b < tFar) counters.hitSampleCap = true;
      b = tFar;
    }
    sampleDepth(b, sb);
    const double half = 0.5 * (b - a);
    tc.composite(sa, half, stencil.h);  // dual cells, as the marcher's leaves
    tc.composite(sb, half, stencil.h);
    if (b >= tFar) break;
    if (tc.neighbourhoodTransparency().transparency < cutoff) {
      counters.terminatedEarly = true;
      break;
    }
    std::copy(sb, sb + kStencilSize, sa);
    a = b;
  }
}

}  // namespace mfrt::core
