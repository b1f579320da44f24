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
#include <type_traits>

#include "core/front_to_back.h"
#include "core/interval.h"
#include "core/optical_sample.h"
#include "core/span_error.h"

namespace mfrt::core {

/// Deepest subdivision accepted; recursion depth, and step / 2^depth stays far above denormals.
constexpr int kMaxSubdivisionDepth = 40;

/// How spans are refined when maxSubdivisionDepth > 0.
enum class AdaptiveRule {
  /// Section 5 as the paper states it: halve while the end samples' transparencies over the
  /// span differ by more than transparencyThreshold.
  TransparencyDifference,
  /// Error control (span_error.h): halve while the span's estimated error (one linear leaf
  /// against two, weighted by the transparency in front of it) exceeds the span's share of
  /// errorTolerance, errorTolerance * length / errorLength.
  ErrorEstimate,
};

/// How one ray is marched; validated by whoever builds it (scene commit), not per sample.
struct MarchSettings {
  double step = 1.0;         ///< grid spacing, world units along the ray (> 0)
  double phaseOrigin = 0.0;  ///< ray parameter of grid point k = 0, world units
  int maxSubdivisionDepth = 0;         ///< halvings allowed per grid span; 0 = fixed step
  double transparencyThreshold = 0.1;  ///< epsilon of section 5, on per-span transparency
  AdaptiveRule adaptiveRule = AdaptiveRule::TransparencyDifference;
  /// ErrorEstimate: the error one ray may accumulate (premultiplied RGBA, estimated), spread
  /// over errorLength so a span of length D may spend errorTolerance D / errorLength.
  double errorTolerance = 1e-3;
  /// World length the tolerance is spread over: at least any ray's path through the volume
  /// (the renderer uses its bounding-box diagonal), so the ray's estimated total stays below
  /// errorTolerance. 0: each interval's own length.
  double errorLength = 0.0;
  /// ErrorEstimate with span bounds: a span longer than this (world units) whose samples all
  /// stay below half its extinction bound is halved although its estimate passes, since a
  /// feature thinner than the span may lie between its samples. 0 disables.
  double featureLength = 0.0;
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

/// A span's samples all below this fraction of its extinction bound: the bound's maximum may
/// be a feature between them (ErrorEstimate with span bounds). 0.5 measured better than 0.1
/// on scenes/thin_shell.json (1.8x less RMSE at 0.85x the samples).
constexpr double kUnseenFraction = 0.5;

/// Read-only inputs of one march, bundled so the recursion passes one pointer.
struct MarchContext {
  std::uint64_t maxSamples;
  int maxDepth;
  double epsilon;
  double cutoff;
  bool errorEstimate = false;     ///< AdaptiveRule::ErrorEstimate
  double tolerancePerLength = 0;  ///< ErrorEstimate: errorTolerance / errorLength
  double featureLength = 0;       ///< ErrorEstimate: MarchSettings::featureLength
};

}  // namespace detail

/// An upper bound of the extinction over a span, and whether it came from one block (then
/// every sub-span has the same bound, and it need not be asked again).
struct SpanExtinctionBound {
  double kappaMax = std::numeric_limits<double>::infinity();
  bool oneBlock = false;
};

/// No bound on a span's extinction: the error-controlled rule samples every midpoint.
struct NoSpanBound {
  static constexpr bool kAvailable = false;
  SpanExtinctionBound operator()(double, double) const { return {}; }
};

namespace detail {

/// Whether an accumulator wants each leaf's midpoint as well (the error AOV's
/// RichardsonAccumulator: `static constexpr bool kSamplesLeafMidpoints = true`).
template <class Accumulator, class = void>
struct SamplesLeafMidpoints : std::false_type {};
template <class Accumulator>
struct SamplesLeafMidpoints<Accumulator, std::void_t<decltype(Accumulator::kSamplesLeafMidpoints)>>
    : std::bool_constant<Accumulator::kSamplesLeafMidpoints> {};

/// Leaf span [u, v], then the early-termination test; false when the ray terminated. An
/// accumulator that samples leaf midpoints gets the midpoint's sample beside the ends; it is
/// not counted in `counters` (no cap or refinement decision sees it), and no position the
/// march samples is a leaf's midpoint, so sampleAt is still called once per position.
template <class Sampler, class Accumulator>
bool compositeLeaf(double u, const OpticalSample& su, double v, const OpticalSample& sv,
                   const MarchContext& ctx, Sampler& sampleAt, Accumulator& acc, RayCounters& counters) {
  const double delta = v - u;
  if constexpr (SamplesLeafMidpoints<Accumulator>::value) {
    const double mid = u + 0.5 * delta;
    if (mid > u && mid < v)
      acc.compositeLinearSpan(su, sampleAt(mid), sv, delta);
    else
      acc.compositeLinearSpan(su, sv, delta);
  } else {
    acc.compositeLinearSpan(su, sv, delta);
  }
  if (acc.transparencyBelow(ctx.cutoff)) {
    counters.terminatedEarly = true;
    return false;
  }
  return true;
}

/// The error-controlled rule (AdaptiveRule::ErrorEstimate) on span [u, v]: sample the
/// midpoint, estimate the leaf's error (span_error.h) times the transparency T in front, and
/// composite the two halves when it is within the span's share of the ray's tolerance, else
/// treat each half the same way. A span whose whole weight T cannot exceed its share is a
/// leaf without a midpoint (behind dense matter spans coarsen to the base grid).
template <class Sampler, class Accumulator, class SpanBound>
bool marchSpanEstimated(double u, const OpticalSample& su, double v, const OpticalSample& sv,
                        int depth, std::uint64_t reserved, const MarchContext& ctx,
                        Sampler& sampleAt, Accumulator& acc, RayCounters& counters,
                        const SpanBound& bound, const SpanExtinctionBound* parent = nullptr) {
  const double delta = v - u;
  const double mid = u + 0.5 * delta;
  const double share = ctx.tolerancePerLength * delta;
  // The estimate is in units of T in front; 2 T bounds any span's error (T and colour).
  const double front = acc.transparency();
  if (depth >= ctx.maxDepth || !(mid > u && mid < v) || !(2.0 * front > share))
    return compositeLeaf(u, su, v, sv, ctx, sampleAt, acc, counters);
  SpanExtinctionBound spanBound;
  if constexpr (SpanBound::kAvailable) {
    // No sample of the span can exceed kappaMax, so the span absorbs and emits at most
    // kappaMax delta (colours <= 1): whatever its shape, its error is within 2 T of that.
    // A parent inside one block hands its bound down (the same value the query would give).
    spanBound = parent && parent->oneBlock ? *parent : bound(u, v);
    if (2.0 * front * spanBound.kappaMax * delta <= share)
      return compositeLeaf(u, su, v, sv, ctx, sampleAt, acc, counters);
  }
  const double kappaMax = spanBound.kappaMax;
  if (counters.samples + 1 + reserved > ctx.maxSamples) {
    counters.hitSampleCap = true;
    return compositeLeaf(u, su, v, sv, ctx, sampleAt, acc, counters);
  }
  const OpticalSample sm = sampleAt(mid);
  ++counters.samples;
  ++counters.subdivisions;
  const double error = front * linearSpanError(su, sm, sv, delta);
  // Samples far below the span's bound, on a span longer than a feature: what the bound
  // says is there may lie between them (a thin shell), which no estimate from them can see.
  bool unseen = false;
  if constexpr (SpanBound::kAvailable)
    unseen = delta > ctx.featureLength && ctx.featureLength > 0.0 &&
             std::max({clampedExtinction(su), clampedExtinction(sm), clampedExtinction(sv)}) < kUnseenFraction * kappaMax;
  if ((error <= share && !unseen) || depth + 1 >= ctx.maxDepth) {
    // Within its share (or as fine as allowed): the two halves, the better of the two models.
    if (!(error <= share)) counters.hitDepthCap = true;
    return compositeLeaf(u, su, mid, sm, ctx, sampleAt, acc, counters) &&
           compositeLeaf(mid, sm, v, sv, ctx, sampleAt, acc, counters);
  }
  return marchSpanEstimated(u, su, mid, sm, depth + 1, reserved, ctx, sampleAt, acc, counters, bound,
                            &spanBound) &&
         marchSpanEstimated(mid, sm, v, sv, depth + 1, reserved, ctx, sampleAt, acc, counters, bound,
                            &spanBound);
}

/// Composite span [u, v] (samples su, sv), halving it per section 5; `reserved` base samples
/// must stay affordable after it. Returns false when the ray terminated early.
template <bool Adaptive, class Sampler, class Accumulator, class SpanBound>
bool marchSpan(double u, const OpticalSample& su, double v, const OpticalSample& sv, int depth,
               std::uint64_t reserved, const MarchContext& ctx, Sampler& sampleAt,
               Accumulator& acc, RayCounters& counters, const SpanBound& bound) {
  const double delta = v - u;
  // Without Adaptive the refinement code is not compiled at all (a fixed-step scene pays
  // nothing for it); with it, maxDepth = 0 still switches it off at run time.
  if constexpr (Adaptive) {
    if (ctx.errorEstimate && ctx.maxDepth > 0)
      return marchSpanEstimated(u, su, v, sv, depth, reserved, ctx, sampleAt, acc, counters, bound);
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
                                     counters, bound) &&
                 marchSpan<Adaptive>(mid, sm, v, sv, depth + 1, reserved, ctx, sampleAt, acc,
                                     counters, bound);
        }
      }
    }
  }
  // Leaf: extinction and opacity-weighted colour linear between the end samples (eq. 18).
  return compositeLeaf(u, su, v, sv, ctx, sampleAt, acc, counters);
}

}  // namespace detail

/// March `interval` (ray parameter, world units) front to back into `acc`: a FrontToBack, or
/// a TransmittanceAccumulator (core/transmittance_accumulator.h) when only T is wanted.
/// `sampleAt(double t)` returns the OpticalSample at t and is called exactly once per position.
/// `Adaptive = false` compiles the fixed-step march only: settings.maxSubdivisionDepth is then
/// ignored, so the caller picks it when that depth is 0 (the two agree bit for bit there).
/// `bound(u, v)` (optional) returns a SpanExtinctionBound of every sample in [u, v]; the
/// error-controlled rule then leaves spans that cannot matter unrefined.
template <bool Adaptive = true, class Sampler, class Accumulator, class SpanBound = NoSpanBound>
void march(const Interval& interval, const MarchSettings& settings, Sampler&& sampleAt,
           Accumulator& acc, RayCounters& counters, const SpanBound& bound = SpanBound{}) {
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
  const double errorLength = settings.errorLength > 0.0 ? settings.errorLength : tFar - tNear;
  const detail::MarchContext ctx{
      static_cast<std::uint64_t>(std::max<std::int64_t>(settings.maxSamplesPerRay, 0)),
      std::clamp(settings.maxSubdivisionDepth, 0, kMaxSubdivisionDepth),
      settings.transparencyThreshold, settings.terminationTransparency,
      settings.adaptiveRule == AdaptiveRule::ErrorEstimate, settings.errorTolerance / errorLength,
      settings.featureLength};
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
    if (!detail::marchSpan<Adaptive>(u, su, v, sv, 0, reserved, ctx, sampleAt, acc, counters, bound))
      return;
    u = v;
    su = sv;
  }
  const OpticalSample sFar = sampleAt(tFar);
  ++counters.samples;
  detail::marchSpan<Adaptive>(u, su, tFar, sFar, 0, 0, ctx, sampleAt, acc, counters, bound);
}

}  // namespace mfrt::core
