// Tests for the error-controlled adaptive rule (AdaptiveRule::ErrorEstimate, core/ray_marcher.h
// and core/span_error.h) on procedural media with known integrals: the error stays below the
// tolerance it promises, linear media are never refined (the leaf is exact there), spans
// behind dense matter coarsen, a span bound skips midpoints and finds a thin feature that
// every sample misses, and splitting at grid points stays bit-identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/ray_marcher.h"
#include "core/span_error.h"
#include "tests/support/known_media.h"

namespace mfrt::core {
namespace {

MarchSettings errorControlled(double step, double tolerance, int depth = 16) {
  MarchSettings s;
  s.step = step;
  s.maxSubdivisionDepth = depth;
  s.adaptiveRule = AdaptiveRule::ErrorEstimate;
  s.errorTolerance = tolerance;
  s.terminationTransparency = 0.0;
  return s;
}

/// A bound of 0 extinction everywhere.
struct ZeroBound {
  static constexpr bool kAvailable = true;
  SpanExtinctionBound operator()(double, double) const { return {0.0, true}; }
};

/// An opaque sheet on [1.30, 1.35] and its exact span bound.
struct Sheet {
  double lo = 1.30, hi = 1.35, kappa = 60.0;
  Vec3 color{1.0f, 0.6f, 0.2f};
  OpticalSample operator()(double t) const {
    return t >= lo && t <= hi ? OpticalSample{color, kappa} : OpticalSample{};
  }
  double transparency(const Interval&) const { return std::exp(-kappa * (hi - lo)); }
};
struct SheetBound {
  static constexpr bool kAvailable = true;
  Sheet sheet;
  SpanExtinctionBound operator()(double u, double v) const {
    return {v >= sheet.lo && u <= sheet.hi ? sheet.kappa : 0.0, false};
  }
};

struct Outcome {
  double errorT, errorC;
  RayCounters counters;
};

template <class Medium, class Bound = NoSpanBound>
Outcome runOn(const Medium& medium, const Interval& interval, const MarchSettings& s,
              const Bound& bound = Bound{}) {
  FrontToBack acc;
  RayCounters counters;
  march(interval, s, medium, acc, counters, bound);
  const double t = medium.transparency(interval);
  double errorC = 0.0;
  for (int c = 0; c < 3; ++c)
    errorC = std::max(errorC, std::abs(acc.color()[c] - double(medium.color[c]) * (1.0 - t)));
  return {std::abs(acc.transparency() - t), errorC, counters};
}

TEST(ErrorControlledMarch, ErrorStaysBelowItsToleranceOnKnownIntegrals) {
  const Interval interval{0.0, 5.0};
  for (double tolerance : {1e-2, 1e-3, 1e-4}) {
    for (double step : {2.0, 1.0}) {
      const Outcome bump = runOn(GaussianBump{}, interval, errorControlled(step, tolerance));
      EXPECT_LE(bump.errorT, tolerance) << tolerance << " " << step;
      EXPECT_LE(bump.errorC, tolerance) << tolerance << " " << step;
      const Outcome waves = runOn(Waves{}, interval, errorControlled(step, tolerance));
      EXPECT_LE(waves.errorT, tolerance) << tolerance << " " << step;
      EXPECT_LE(waves.errorC, tolerance) << tolerance << " " << step;
      EXPECT_FALSE(bump.counters.hitDepthCap);
      EXPECT_FALSE(waves.counters.hitDepthCap);
    }
  }
}

TEST(ErrorControlledMarch, TighterToleranceCostsMoreSamplesAndGivesLessError) {
  const Interval interval{0.0, 5.0};
  double previousError = 1.0;
  std::uint64_t previousSamples = 0;
  for (double tolerance : {3e-2, 3e-3, 3e-4, 3e-5}) {
    const Outcome o = runOn(GaussianBump{}, interval, errorControlled(2.0, tolerance));
    EXPECT_GT(o.counters.samples, previousSamples) << tolerance;
    EXPECT_LT(o.errorT, previousError) << tolerance;
    previousSamples = o.counters.samples;
    previousError = o.errorT;
  }
}

TEST(ErrorControlledMarch, LinearMediaNeedNoRefinementBeyondOneMidpointPerSpan) {
  // kappa and emission linear in t: the leaf is exact, the estimate 0, so each base span
  // costs its one test midpoint and is never halved twice, at any tolerance.
  const auto linear = [](double t) { return OpticalSample{Vec3(0.5f), 0.1 + 0.2 * t}; };
  MarchSettings s = errorControlled(1.0, 1e-9);
  FrontToBack acc;
  RayCounters counters;
  march(Interval{0.0, 4.0}, s, linear, acc, counters);
  EXPECT_EQ(counters.samples, 5u + 4u);  // 5 grid samples and one midpoint per span
  EXPECT_FALSE(counters.hitDepthCap);
  EXPECT_NEAR(acc.transparency(), std::exp(-(0.1 * 4.0 + 0.1 * 16.0)), 1e-9);
}

TEST(ErrorControlledMarch, SpansBehindDenseMatterCoarsen) {
  // The same bump behind an opaque-ish wall: the bump's spans may spend tolerance / T.
  GaussianBump bump;
  const auto behindWall = [&](double t) {
    OpticalSample s = bump(t);
    if (t < 0.5) s.extinction += 12.0;  // T ~ exp(-6) after the wall
    return s;
  };
  const auto bumpOnly = [&](double t) { return bump(t); };
  MarchSettings s = errorControlled(0.5, 1e-4);
  FrontToBack a, b;
  RayCounters ca, cb;
  march(Interval{0.5, 5.0}, s, bumpOnly, a, ca);
  march(Interval{0.0, 5.0}, s, behindWall, b, cb);
  EXPECT_LT(cb.subdivisions, ca.subdivisions / 2);
}

TEST(ErrorControlledMarch, SpanBoundSkipsMidpointsWhereNothingCanMatter) {
  // A bound of 0 extinction everywhere: no midpoint is sampled.
  const auto empty = [](double) { return OpticalSample{}; };
  FrontToBack acc;
  RayCounters counters;
  march(Interval{0.0, 4.0}, errorControlled(1.0, 1e-6), empty, acc, counters, ZeroBound{});
  EXPECT_EQ(counters.subdivisions, 0u);
  EXPECT_EQ(counters.samples, 5u);
}

TEST(ErrorControlledMarch, SpanBoundFindsAThinSheetThatEverySampleMisses) {
  // An opaque sheet on [1.30, 1.35]: base step 1, so neither the grid samples nor the first
  // midpoints (1.5, 2.5) see it, and without a bound the estimate is 0 and the sheet is lost.
  const Interval interval{0.0, 4.0};
  MarchSettings s = errorControlled(1.0, 1e-3, 12);
  const Outcome blind = runOn(Sheet{}, interval, s);
  EXPECT_GT(blind.errorT, 0.9);  // missed entirely: T = 1 instead of exp(-3)
  s.featureLength = 1.0 / 64.0;
  const Outcome found = runOn(Sheet{}, interval, s, SheetBound{});
  // The sheet's edges are steps in kappa, where the linear leaf is first order: the rule
  // refines them to its cap, so the error is that of a 2^-12 span at each edge.
  EXPECT_LT(found.errorT, 0.02);
  EXPECT_LT(found.errorC, 0.02);
  EXPECT_LT(found.counters.samples, 200u);  // refined only around the sheet
}

TEST(ErrorControlledMarch, SplittingAtGridPointsIsBitIdentical) {
  // With the tolerance spread over a fixed length (as the renderer does), each span's share
  // and the transparency in front are the same whether or not the interval is split.
  const GaussianBump bump;
  const Interval whole{0.13, 4.91};
  MarchSettings s = errorControlled(0.25, 1e-4);
  s.errorLength = 10.0;
  s.terminationTransparency = 0.05;
  FrontToBack a;
  RayCounters ca;
  march(whole, s, bump, a, ca);
  EXPECT_GT(ca.subdivisions, 0u);
  FrontToBack b;
  RayCounters cb;
  const double g1 = 7 * s.step, g2 = 11 * s.step;
  march({whole.tNear, g1}, s, bump, b, cb);
  march({g1, g2}, s, bump, b, cb);
  march({g2, whole.tFar}, s, bump, b, cb);
  const double ta = a.transparency(), tb = b.transparency();
  EXPECT_EQ(std::memcmp(&ta, &tb, sizeof ta), 0);
  EXPECT_EQ(a.color(), b.color());
  EXPECT_EQ(ca.samples + 2, cb.samples);  // each cut point is sampled as an end twice
  EXPECT_EQ(ca.subdivisions, cb.subdivisions);
}

TEST(SpanError, ZeroForLinearAndGrowsWithCurvature) {
  const OpticalSample a{Vec3(0.5f), 1.0}, m{Vec3(0.5f), 1.5}, b{Vec3(0.5f), 2.0};
  EXPECT_DOUBLE_EQ(linearSpanError(a, m, b, 1.0), 0.0);
  const OpticalSample bent{Vec3(0.5f), 2.5};
  EXPECT_GT(linearSpanError(a, bent, b, 1.0), linearSpanError(a, OpticalSample{Vec3(0.5f), 1.7}, b, 1.0));
  // Opaque front: both models are opaque at u, nothing to refine; opaque behind: refine.
  const OpticalSample opaque{Vec3(1.0f), std::numeric_limits<double>::infinity()};
  EXPECT_EQ(linearSpanError(opaque, m, b, 1.0), 0.0);
  EXPECT_TRUE(std::isinf(linearSpanError(a, m, opaque, 1.0)));
  // NaN counts as transparent, as in the compositor.
  const OpticalSample nan{Vec3(1.0f), std::nan("")};
  EXPECT_TRUE(std::isfinite(linearSpanError(a, nan, b, 1.0)));
}

}  // namespace
}  // namespace mfrt::core
