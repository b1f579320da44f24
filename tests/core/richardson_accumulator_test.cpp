// The error AOV's accumulator (core/richardson_accumulator.h) on media with known integrals:
// its ray result is FrontToBack's to the bit; media the linear-span model integrates exactly
// (constant and linear extinction) have an estimate of 0; on smooth media, where the model's
// error falls as the square of the step (the case Richardson's estimate is made for), both
// Richardson differences tend to their multiples of the true error, which the error AOV is
// above; the march hands the accumulator each leaf's midpoint once, uncounted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "core/front_to_back.h"
#include "core/ray_marcher.h"
#include "core/richardson_accumulator.h"
#include "tests/support/known_media.h"

namespace mfrt::core {
namespace {

MarchSettings fixedStep(double step) {
  MarchSettings s;
  s.step = step;
  s.terminationTransparency = 0.0;
  return s;
}

/// A wider, fainter bump than the default: the error falls as step^2 over the steps used.
GaussianBump smoothBump() {
  GaussianBump b;
  b.width = 0.6;
  b.peak = 1.5;
  return b;
}

/// The largest premultiplied RGBA channel's error of `acc` against the constant-colour exact
/// result (C = c (1 - T), A = 1 - T).
double trueError(const RichardsonAccumulator& acc, const Vec3& c, double exactT) {
  double e = std::abs(acc.transparency() - exactT);
  for (int k = 0; k < 3; ++k) e = std::max(e, std::abs(acc.color()[k] - double(c[k]) * (1.0 - exactT)));
  return e;
}

TEST(RichardsonAccumulator, RayResultIsFrontToBacksToTheBit) {
  const GaussianBump bump = smoothBump();
  const Interval interval{0.0, 5.0};
  FrontToBack plain;
  RichardsonAccumulator twin;
  RayCounters a, b;
  march(interval, fixedStep(0.3), bump, plain, a);
  march(interval, fixedStep(0.3), bump, twin, b);
  EXPECT_EQ(plain.transparency(), twin.transparency());
  EXPECT_EQ(plain.logTransparency(), twin.logTransparency());
  for (int k = 0; k < 3; ++k) EXPECT_EQ(plain.color()[k], twin.color()[k]);
  EXPECT_EQ(a.samples, b.samples);
}

TEST(RichardsonAccumulator, ExactMediaHaveNoEstimatedError) {
  const Vec3 c(0.4f, 0.6f, 0.8f);
  for (const auto& medium : {std::function<OpticalSample(double)>([&](double) { return OpticalSample{c, 0.7}; }),
                             std::function<OpticalSample(double)>([&](double t) { return OpticalSample{c, 0.1 + 0.3 * t}; })}) {
    RichardsonAccumulator acc;
    RayCounters counters;
    march(Interval{0.0, 4.0}, fixedStep(0.25), medium, acc, counters);
    acc.endInterval();
    EXPECT_LT(acc.errorEstimate(), 1e-14);
  }
}

TEST(RichardsonAccumulator, RichardsonIsAsymptoticallyExactOnASmoothMedium) {
  // The interval ends on the bump's flank, where the linear-span model's error is the
  // trapezoid's h^2 term (Euler-Maclaurin's end-point term): |coarse - fine| / 3 -> the true
  // error and |finer - fine| -> 3/4 of it as h -> 0, and the AOV is above the true error.
  const GaussianBump bump = smoothBump();
  const Interval interval{0.0, 2.0};
  const double exactT = bump.transparency(interval);
  double previous = 0.0;
  for (const double step : {0.2, 0.1, 0.05, 0.025}) {
    RichardsonAccumulator acc;
    RayCounters counters;
    march(interval, fixedStep(step), bump, acc, counters);
    const double truth = trueError(acc, bump.color, exactT);
    const double r = acc.richardsonEstimate();
    const double halving = acc.halvingDifference();
    ASSERT_GT(truth, 0.0) << step;
    EXPECT_GT(r, truth / 1.3) << "step " << step;
    EXPECT_LT(r, truth * 1.3) << "step " << step;
    EXPECT_GT(halving, 0.75 * truth / 1.1) << "step " << step;
    EXPECT_LT(halving, 0.75 * truth * 1.1) << "step " << step;
    EXPECT_GE(acc.errorEstimate(), truth) << "step " << step;
    EXPECT_LE(acc.errorEstimate(), 2.0 * truth) << "step " << step;
    if (previous > 0.0) EXPECT_NEAR(previous / truth, 4.0, 0.6) << "error ~ step^2 at step " << step;
    previous = truth;
  }
}

TEST(RichardsonAccumulator, TheMarchSamplesEachLeafsMidpointOnceUncounted) {
  // Fixed step and the error-controlled rule: every position is sampled once; the extra
  // positions are exactly the leaves' midpoints, and the counters are those of a plain march.
  const GaussianBump bump = smoothBump();
  for (const bool adaptive : {false, true}) {
    MarchSettings settings = fixedStep(0.4);
    if (adaptive) {
      settings.maxSubdivisionDepth = 4;
      settings.adaptiveRule = AdaptiveRule::ErrorEstimate;
      settings.errorTolerance = 1e-4;
    }
    std::vector<double> plainPositions, twinPositions;
    FrontToBack plain;
    RichardsonAccumulator twin;
    RayCounters a, b;
    march(Interval{0.0, 5.0}, settings, [&](double t) { plainPositions.push_back(t); return bump(t); }, plain, a);
    march(Interval{0.0, 5.0}, settings, [&](double t) { twinPositions.push_back(t); return bump(t); }, twin, b);
    EXPECT_EQ(a.samples, b.samples);
    EXPECT_EQ(a.subdivisions, b.subdivisions);
    EXPECT_EQ(plain.transparency(), twin.transparency());
    std::sort(plainPositions.begin(), plainPositions.end());
    std::sort(twinPositions.begin(), twinPositions.end());
    EXPECT_EQ(std::adjacent_find(twinPositions.begin(), twinPositions.end()), twinPositions.end())
        << "a position sampled twice, adaptive " << adaptive;
    // n samples make n - 1 leaves, each with one midpoint.
    EXPECT_EQ(twinPositions.size(), 2 * plainPositions.size() - 1) << "adaptive " << adaptive;
    EXPECT_TRUE(std::includes(twinPositions.begin(), twinPositions.end(), plainPositions.begin(), plainPositions.end()));
    if (adaptive) EXPECT_GT(a.subdivisions, 0u);
  }
}

TEST(RichardsonAccumulator, EachIntervalPairsItsOwnLeaves) {
  // Two intervals with a gap: a leaf pair across the gap would merge spans that are not
  // neighbours. Marched as one interval's halves, the estimate is the same as each alone.
  const GaussianBump bump = smoothBump();
  RichardsonAccumulator split, whole;
  RayCounters a, b;
  march(Interval{0.0, 2.4}, fixedStep(0.3), bump, split, a);
  split.endInterval();
  march(Interval{2.4, 4.8}, fixedStep(0.3), bump, split, a);
  march(Interval{0.0, 4.8}, fixedStep(0.3), bump, whole, b);
  // 8 leaves per half: the pairs are the same, so the estimates agree.
  EXPECT_NEAR(split.errorEstimate(), whole.errorEstimate(), 1e-12);
  EXPECT_GT(whole.errorEstimate(), 0.0);
}

}  // namespace
}  // namespace mfrt::core
