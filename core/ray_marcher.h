// Marching one ray interval into a FrontToBack, with the adaptive supersampling of section 5:
// a span is halved while the transparencies of its two end samples differ by more than epsilon.
// Header-only so the sampler is a template parameter: no virtual call or std::function per sample.
//
// Scheme. Sample positions are tNear, every grid point phaseOrigin + k step strictly inside
// (tNear, tFar), and tFar. Each span [u, v] between consecutive positions has samples s_u, s_v
// at its ends. If adaptive (depth < maxSubdivisionDepth and sample budget left) and
// |exp(-kappa_u D) - exp(-kappa_v D)| > epsilon, D = v - u, the midpoint is sampled and both
// halves are treated the same way, front half first. A leaf span is integrated with extinction
// and opacity-weighted colour linear between its end samples (FrontToBack::compositeLinearSpan):
// ln T by the trapezoidal rule, exact for kappa linear in t (eq. 18), colour weights summing to
// exactly f_m of the span, so constant colour is eq. (27).
// Because the grid is global, splitting an interval at a grid point g (computed as
// phaseOrigin + k step) gives the same positions, spans and composites, bit for bit.
// Early termination: after a leaf, stop once T < terminationTransparency (0 disables); the
// neglected rest contributes at most that T times its colour.
// Robustness: NaN extinction never refines (comparisons with NaN are false) and composites as
// transparent; depth and sample caps bound every ray; grid indices are integers and positions
// that do not increase (t + step == t far from the origin) are skipped and counted, so a
// degenerate step ends in a bounded number of iterations with `degenerateStep` set.
// Riemann quadrature (settings.riemann, for matching renderers that march that way, such as
// OpenVDB's vdb_render): only the grid points in (tNear, tFar] are sampled, each held constant
// over one whole step (FrontToBack::composite(s, step)); no end samples, no subdivision.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/front_to_back.h"
#include "core/interval.h"
#include "core/optical_sample.h"

namespace mfrt::core {

/// Deepest subdivision accepted; recursion depth, and step / 2^depth stays far above denormals.
constexpr int kMaxSubdivisionDepth = 40;

/// How one ray is marched; validated by whoever builds it (scene commit), not per sample.
struct MarchSettings {
  double step = 1.0;         ///< grid spacing, world units along the ray (> 0)
  double phaseOrigin = 0.0;  ///< ray parameter of grid point k = 0, world units
  int maxSubdivisionDepth = 0;         ///< halvings allowed per grid span; 0 = fixed step
  double transparencyThreshold = 0.1;  ///< epsilon of section 5, on per-span transparency
  std::int64_t maxSamplesPerRay = std::int64_t{1} << 20;  ///< sampler calls per ray (counters)
  double terminationTransparency = 1e-4;  ///< early termination once T < this; 0 disables
  /// Riemann sum instead of linear spans: each grid point in (tNear, tFar] composited as a
  /// constant sample over one step (maxSubdivisionDepth is then ignored).
  bool riemann = false;
};

/// What marching did to one ray; accumulates over the intervals of that ray.
struct RayCounters {
  std::uint64_t samples = 0;       ///< sampler evaluations
  std::uint64_t subdivisions = 0;  ///< spans halved (each adds one sample)
  bool terminatedEarly = false;    ///< stopped because T fell below terminationTransparency
  bool hitDepthCap = false;        ///< a span still exceeded epsilon where it could not be halved
  bool hitSampleCap = false;       ///< maxSamplesPerRay limited the grid or a subdivision
  bool degenerateStep = false;     ///< step invalid or below the resolution of t; grid reduced
};

namespace detail {

/// Read-only inputs of one march, bundled so the recursion passes one pointer.
struct MarchContext {
  std::uint64_t maxSamples;
  int maxDepth;
  double epsilon;
  double cutoff;
};

/// Composite span [u, v] (samples su, sv), halving it per section 5; `reserved` base samples
/// must stay affordable after it. Returns false when the ray terminated early.
template <bool Adaptive, class Sampler, class Accumulator>
bool marchSpan(double u, const OpticalSample& su, double v, const OpticalSample& sv, int depth,
               std::uint64_t reserved, const MarchContext& ctx, Sampler& sampleAt,
               Accumulator& acc, RayCounters& counters) {
  const double delta = v - u;
  // Without Adaptive the refinement code is not compiled at all (a fixed-step scene pays
  // nothing for it); with it, maxDepth = 0 still switches it off at run time.
  if constexpr (Adaptive) {
    if (ctx.maxDepth > 0) {
      // Section 5: refine where consecutive samples' transparencies over this span differ
      // by more than epsilon. expm1 differences keep thin spans exact; NaN makes it false.
      const double difference =
          std::abs(std::expm1(-su.extinction * delta) - std::expm1(-sv.extinction * delta));
      if (difference > ctx.epsilon) {
        const double mid = u + 0.5 * delta;
        if (depth >= ctx.maxDepth || !(mid > u && mid < v)) {
          counters.hitDepthCap = true;  // depth cap, or the span is two adjacent doubles
        } else if (counters.samples + 1 + reserved > ctx.maxSamples) {
          counters.hitSampleCap = true;
        } else {
          const OpticalSample sm = sampleAt(mid);
          ++counters.samples;
          ++counters.subdivisions;
          return marchSpan<Adaptive>(u, su, mid, sm, depth + 1, reserved, ctx, sampleAt, acc,
                                     counters) &&
                 marchSpan<Adaptive>(mid, sm, v, sv, depth + 1, reserved, ctx, sampleAt, acc,
                                     counters);
        }
      }
    }
  }
  // Leaf: extinction and opacity-weighted colour linear between the end samples (eq. 18).
  acc.compositeLinearSpan(su, sv, delta);
  if (acc.transparencyBelow(ctx.cutoff)) {
    counters.terminatedEarly = true;
    return false;
  }
  return true;
}

}  // namespace detail

/// March `interval` (ray parameter, world units) front to back into `acc`: a FrontToBack, or
/// a TransmittanceAccumulator (core/transmittance_accumulator.h) when only T is wanted.
/// `sampleAt(double t)` returns the OpticalSample at t and is called exactly once per position.
/// `Adaptive = false` compiles the fixed-step march only: settings.maxSubdivisionDepth is then
/// ignored, so the caller picks it when that depth is 0 (the two agree bit for bit there).
template <bool Adaptive = true, class Sampler, class Accumulator>
void march(const Interval& interval, const MarchSettings& settings, Sampler&& sampleAt,
           Accumulator& acc, RayCounters& counters) {
  const double tNear = interval.tNear;
  const double tFar = interval.tFar;
  const double step = settings.step;
  if (!(tNear < tFar)) {  // empty, zero length or NaN: nothing absorbs
    // Far from the origin a whole volume can collapse to one value of t (its extent is
    // below the resolution of t, so t + step == t too): flag it, so the frame is warned
    // about instead of silently missing the volume (hard case 15).
    if (tNear == tFar && std::isfinite(tNear) && tNear + step == tNear)
      counters.degenerateStep = true;
    return;
  }
  if (!std::isfinite(tNear) || !std::isfinite(tFar) || !(step > 0.0) || !std::isfinite(step)) {
    counters.degenerateStep = true;  // unbounded interval or invalid step: refuse, do not guess
    return;
  }
  const detail::MarchContext ctx{
      static_cast<std::uint64_t>(std::max<std::int64_t>(settings.maxSamplesPerRay, 0)),
      std::clamp(settings.maxSubdivisionDepth, 0, kMaxSubdivisionDepth),
      settings.transparencyThreshold, settings.terminationTransparency};
  if (acc.transparencyBelow(ctx.cutoff)) {  // an earlier interval of this ray already terminated
    counters.terminatedEarly = true;
    return;
  }
  if (counters.samples + 2 > ctx.maxSamples) {  // cannot afford both ends
    counters.hitSampleCap = true;
    return;
  }

  // Grid indices bracketing the interval, with a margin for rounding of the quotient; positions
  // outside (tNear, tFar) are skipped below. Beyond 2^53 the integer k (and k step) no longer
  // resolve one step, so such a grid is degenerate and the interval is one span.
  constexpr double kMaxGridIndex = 9007199254740992.0;  // 2^53
  const double qNear = std::floor((tNear - settings.phaseOrigin) / step) - 2.0;
  const double qFar = std::ceil((tFar - settings.phaseOrigin) / step) + 2.0;
  std::int64_t kBegin = 1;
  std::int64_t kEnd = 0;
  if (std::abs(qNear) < kMaxGridIndex && std::abs(qFar) < kMaxGridIndex) {
    kBegin = static_cast<std::int64_t>(qNear);
    kEnd = static_cast<std::int64_t>(qFar);
  } else {
    counters.degenerateStep = true;
  }

  if (settings.riemann) {  // grid points in (tNear, tFar], each held over one step
    double lastPosition = -std::numeric_limits<double>::infinity();
    std::uint64_t skipped = 0;
    for (std::int64_t k = kBegin; k <= kEnd; ++k) {
      const double v = settings.phaseOrigin + static_cast<double>(k) * step;
      if (!(v > lastPosition)) {  // t + step == t: bound the iterations as below
        counters.degenerateStep = true;
        if (++skipped > ctx.maxSamples) {
          counters.hitSampleCap = true;
          return;
        }
        continue;
      }
      lastPosition = v;
      if (v <= tNear) continue;
      if (v > tFar) break;
      if (counters.samples + 1 > ctx.maxSamples) {
        counters.hitSampleCap = true;
        return;
      }
      acc.composite(sampleAt(v), step);
      ++counters.samples;
      if (acc.transparencyBelow(ctx.cutoff)) {
        counters.terminatedEarly = true;
        return;
      }
    }
    return;
  }

  double u = tNear;
  OpticalSample su = sampleAt(u);
  ++counters.samples;
  double lastPosition = -std::numeric_limits<double>::infinity();
  std::uint64_t skipped = 0;
  for (std::int64_t k = kBegin; k <= kEnd; ++k) {
    const double v = settings.phaseOrigin + static_cast<double>(k) * step;
    if (!(v > lastPosition)) {  // t + step == t: k moved, the position did not
      counters.degenerateStep = true;
      if (++skipped > ctx.maxSamples) {  // bound the iterations, not only the samples
        counters.hitSampleCap = true;
        break;
      }
      continue;
    }
    lastPosition = v;
    if (v <= tNear) continue;
    if (v >= tFar) break;
    // Keep one sample for tFar, so a capped ray still covers its interval (coarsely).
    if (counters.samples + 2 > ctx.maxSamples) {
      counters.hitSampleCap = true;
      break;
    }
    const OpticalSample sv = sampleAt(v);
    ++counters.samples;
    // Base samples still to come: at most the remaining grid indices, plus tFar.
    const std::uint64_t reserved = static_cast<std::uint64_t>(kEnd - k) + 1;
    if (!detail::marchSpan<Adaptive>(u, su, v, sv, 0, reserved, ctx, sampleAt, acc, counters))
      return;
    u = v;
    su = sv;
  }
  const OpticalSample sFar = sampleAt(tFar);
  ++counters.samples;
  detail::marchSpan<Adaptive>(u, su, tFar, sFar, 0, 0, ctx, sampleAt, acc, counters);
}

}  // namespace mfrt::core
