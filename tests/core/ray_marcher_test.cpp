// Tests for march(): analytic slabs at many steps (eq. 18), invariance under rescaling and under
// splitting at grid points, convergence of section 5's adaptive rule on a step in kappa, and the
// guards: NaN samplers, caps, early termination and degenerate steps all end, and end flagged.
#include "core/ray_marcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/continuum_reference.h"

namespace mfrt::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

struct Result {
  double transparency;
  DVec3 color;
  RayCounters counters;
};

template <class Sampler>
Result run(const Interval& interval, const MarchSettings& settings, Sampler&& sampler) {
  FrontToBack acc;
  RayCounters counters;
  march(interval, settings, sampler, acc, counters);
  return {acc.transparency(), acc.color(), counters};
}

MarchSettings fixedStep(double step, double phaseOrigin = 0.0) {
  MarchSettings s;
  s.step = step;
  s.phaseOrigin = phaseOrigin;
  s.terminationTransparency = 0.0;
  return s;
}

/// Slab on [t0, t1] with kappa and colour linear in t; transparent outside.
struct LinearSlab {
  double t0 = 0.5, t1 = 4.5;
  double k0 = 0.2, k1 = 0.15;  // kappa(t) = k0 + k1 (t - t0), per world unit
  // Opacity-weighted colour (emission c kappa) linear too: e(t) = e0 + e1 (t - t0), the
  // quantity that interpolates linearly by Theorem 1; colour = e / kappa.
  DVec3 e0{0.04, 0.18, 0.1}, e1{0.05, 0.02, 0.07};

  OpticalSample operator()(double t) const {
    if (!(t >= t0 && t <= t1)) return {};
    const double s = t - t0;
    const double kappa = k0 + k1 * s;
    return {Vec3((e0 + e1 * s) / kappa), kappa};
  }
  double length() const { return t1 - t0; }
  /// eq. (18): T = exp(-int kappa) = exp(-(k0 L + k1 L^2 / 2)).
  double transparency() const { return std::exp(-(k0 * length() + 0.5 * k1 * length() * length())); }
  /// C = int e T ds = e0 I + e1 J with I = int T ds (by erf) and J = int s T ds =
  /// (1 - T(L) - k0 I) / k1 (since kappa T = -dT/ds).
  DVec3 color() const {
    const double L = length();
    const double z0 = std::sqrt(0.5 * k1) * (k0 / k1);
    const double z1 = std::sqrt(0.5 * k1) * (L + k0 / k1);
    const double integralT = std::exp(k0 * k0 / (2 * k1)) * std::sqrt(2 / k1) * 0.5 *
                             std::sqrt(kPi) * (std::erf(z1) - std::erf(z0));
    const double integralST = (1.0 - transparency() - k0 * integralT) / k1;
    return e0 * integralT + e1 * integralST;
  }
};

/// Empty for t < x0, extinction kappa (colour `color`) from x0 on: the hardest case for a grid.
struct StepSlab {
  double x0;
  double kappa = 4.0;
  OpticalSample operator()(double t) const {
    return t >= x0 ? OpticalSample{Vec3(1.0f, 0.5f, 0.25f), kappa} : OpticalSample{};
  }
  double transparency(double tFar) const { return std::exp(-kappa * (tFar - x0)); }
};

double maxAbs(const DVec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

TEST(RayMarcher, HomogeneousSlabIsExactAtEveryStep) {
  const double kappa = 0.7;
  const Vec3 c(0.3f, 0.6f, 0.9f);
  auto sampler = [&](double) { return OpticalSample{c, kappa}; };
  const Interval slab{0.3, 2.9};
  const double expectedT = std::exp(-kappa * slab.length());
  for (double step : {1.0, 0.5, 0.25, 1.0 / 3.0, 1.0 / 7.0}) {
    for (int depth : {0, 8}) {
      MarchSettings s = fixedStep(step);
      s.maxSubdivisionDepth = depth;
      const Result r = run(slab, s, sampler);
      // The brief's bound is 1e-5; only rounding separates the scheme from eq. (18) here.
      EXPECT_NEAR(r.transparency, expectedT, 1e-14) << step;
      EXPECT_NEAR(r.color.y, 0.6f * (1 - expectedT), 1e-14) << step;
      EXPECT_EQ(r.counters.subdivisions, 0u);  // equal neighbours never refine
    }
  }
}

TEST(RayMarcher, LinearSlabIsExactAtEveryStep) {
  const LinearSlab slab;
  const Interval interval{slab.t0, slab.t1};
  const double expectedT = slab.transparency();
  const DVec3 expectedC = slab.color();
  for (double step : {1.0, 0.5, 0.25, 1.0 / 3.0, 1.0 / 7.0, 1.0 / 64.0}) {
    const Result r = run(interval, fixedStep(step), slab);
    // Trapezoidal ln T is exact for linear kappa, at any step.
    EXPECT_NEAR(r.transparency, expectedT, 1e-14) << step;
    // The leaf integrates linear kappa and opacity-weighted colour up to its quadrature, so C
    // too is exact at every step (the brief's 1e-5; float colour of the samples adds ~1e-8).
    EXPECT_LT(maxAbs(r.color - expectedC), 1e-7) << step;
  }
  // And adaptive.
  MarchSettings adaptive = fixedStep(1.0);
  adaptive.maxSubdivisionDepth = 6;
  adaptive.transparencyThreshold = 0.01;
  const Result a = run(interval, adaptive, slab);
  EXPECT_NEAR(a.transparency, expectedT, 1e-14);
  EXPECT_LT(maxAbs(a.color - expectedC), 1e-7);
}

TEST(RayMarcher, ScalingLengthsUpAndExtinctionDownChangesNothing) {
  const LinearSlab slab;
  const Result reference = run({slab.t0, slab.t1}, fixedStep(1.0 / 3.0, 0.1), slab);
  for (double scale : {1e-3, 1e3}) {
    // The same medium stretched by `scale`: positions x scale, kappa / scale, colour unchanged.
    auto scaled = [&](double t) {
      OpticalSample s = slab(t / scale);
      s.extinction /= scale;
      return s;
    };
    MarchSettings s = fixedStep(scale / 3.0, 0.1 * scale);
    const Result r = run({slab.t0 * scale, slab.t1 * scale}, s, scaled);
    EXPECT_NEAR(r.transparency, reference.transparency, 1e-14) << scale;
    EXPECT_LT(maxAbs(r.color - reference.color), 1e-14) << scale;
    EXPECT_EQ(r.counters.samples, reference.counters.samples) << scale;
  }
}

TEST(RayMarcher, SplittingAtGridPointsIsBitIdentical) {
  const LinearSlab slab;
  const Interval whole{slab.t0 - 0.01, slab.t1 + 0.37};
  for (int depth : {0, 6}) {
    for (double cutoff : {0.0, 0.3}) {  // 0.3: terminate inside the slab
      MarchSettings s = fixedStep(1.0 / 7.0, 0.05);
      s.maxSubdivisionDepth = depth;
      s.transparencyThreshold = 0.01;
      s.terminationTransparency = cutoff;
      const Result unsplit = run(whole, s, slab);
      if (depth > 0) {
        EXPECT_GT(unsplit.counters.subdivisions, 0u);
      }
      // Pieces cut at grid points k = 9 and k = 20 (t = 1.336, 2.907).
      const double g1 = s.phaseOrigin + 9.0 * s.step;
      const double g2 = s.phaseOrigin + 20.0 * s.step;
      FrontToBack acc;
      RayCounters counters;
      march({whole.tNear, g1}, s, slab, acc, counters);
      march({g1, g2}, s, slab, acc, counters);
      march({g2, whole.tFar}, s, slab, acc, counters);
      // Bitwise, not approximately: a ray that crosses brick or node boundaries at grid points
      // must not show seams.
      const double splitT = acc.transparency();
      EXPECT_EQ(std::memcmp(&unsplit.transparency, &splitT, sizeof(double)), 0);
      EXPECT_EQ(acc.color(), unsplit.color) << depth << " " << cutoff;
      EXPECT_EQ(acc.transparency(), unsplit.transparency);
      EXPECT_EQ(counters.terminatedEarly, unsplit.counters.terminatedEarly);
    }
  }
}

TEST(RayMarcher, SamplerCalledOncePerPosition) {
  const StepSlab slab{1.37};
  std::vector<double> positions;
  auto recording = [&](double t) {
    positions.push_back(t);
    return slab(t);
  };
  MarchSettings s = fixedStep(0.5);
  s.maxSubdivisionDepth = 10;
  const Result r = run({0.1, 3.0}, s, recording);
  EXPECT_EQ(positions.size(), r.counters.samples);
  std::sort(positions.begin(), positions.end());
  EXPECT_EQ(std::adjacent_find(positions.begin(), positions.end()), positions.end());
  EXPECT_EQ(positions.front(), 0.1);
  EXPECT_EQ(positions.back(), 3.0);
  EXPECT_EQ(r.counters.samples, 7u + r.counters.subdivisions);  // 0.1, 0.5..2.5, 3.0 + midpoints
}

TEST(RayMarcher, AdaptiveErrorFallsWithEpsilon) {
  // Mean over 64 positions of the step, so the comparison does not hinge on where one x0 falls.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> where(0.5, 2.5);
  std::vector<double> edges(64);
  for (double& x : edges) x = where(rng);
  const Interval interval{0.0, 3.0};
  const int depthCap = 12;
  double previous = kInf;
  for (double epsilon : {0.2, 0.1, 0.05, 0.02}) {
    double meanError = 0.0;
    for (double x0 : edges) {
      const StepSlab slab{x0};
      std::vector<double> positions;
      auto recording = [&](double t) {
        positions.push_back(t);
        return slab(t);
      };
      MarchSettings s = fixedStep(1.0);
      s.maxSubdivisionDepth = depthCap;
      s.transparencyThreshold = epsilon;
      s.maxSamplesPerRay = 200;
      const Result r = run(interval, s, recording);
      meanError += std::abs(r.transparency - slab.transparency(interval.tFar)) / edges.size();
      EXPECT_FALSE(r.counters.hitDepthCap);
      EXPECT_FALSE(r.counters.hitSampleCap);
      EXPECT_LE(r.counters.samples, 200u);
      std::sort(positions.begin(), positions.end());
      for (size_t i = 1; i < positions.size(); ++i) {
        EXPECT_GE(positions[i] - positions[i - 1], std::ldexp(s.step, -depthCap));
      }
    }
    EXPECT_LT(meanError, 0.75 * previous) << epsilon;  // ~ halves as epsilon halves
    previous = meanError;
  }
}

TEST(RayMarcher, AdaptiveWithZeroEpsilonConvergesToContinuum) {
  const StepSlab slab{1.2345};
  const Interval interval{0.0, 3.0};
  MarchSettings s = fixedStep(1.0);
  s.transparencyThreshold = 0.0;
  s.maxSubdivisionDepth = 10;
  const Result shallow = run(interval, s, slab);
  s.maxSubdivisionDepth = 30;
  const Result deep = run(interval, s, slab);
  const double expectedT = slab.transparency(interval.tFar);
  EXPECT_TRUE(deep.counters.hitDepthCap);  // epsilon 0 can only stop at the cap
  EXPECT_FALSE(deep.counters.hitSampleCap);
  EXPECT_LT(std::abs(deep.transparency - expectedT), 1e-8);
  EXPECT_LT(std::abs(deep.color.x - (1 - expectedT)), 1e-8);
  EXPECT_LT(std::abs(deep.transparency - expectedT), std::abs(shallow.transparency - expectedT));
  // And the fixed-step continuum reference agrees with both to its (first-order) accuracy.
  const ContinuumResult ref = integrateContinuum(interval, slab, 1.0, 1e-5, 16);
  EXPECT_NEAR(ref.transparency, deep.transparency, 1e-4);
}

TEST(RayMarcher, NaNExtinctionNeverRefinesAndIsTransparent) {
  auto nanSampler = [](double t) {
    return OpticalSample{Vec3(1.0f), std::fmod(t, 0.5) < 0.25 ? kNaN : 3.0};
  };
  MarchSettings s = fixedStep(0.125);
  s.maxSubdivisionDepth = 40;
  s.transparencyThreshold = 0.0;
  const Result allNaN = run({0.0, 10.0}, s, [](double) { return OpticalSample{Vec3(1.0f), kNaN}; });
  EXPECT_EQ(allNaN.counters.subdivisions, 0u);
  EXPECT_EQ(allNaN.transparency, 1.0);
  EXPECT_EQ(allNaN.color, DVec3(0.0));
  const Result mixed = run({0.0, 10.0}, s, nanSampler);
  EXPECT_TRUE(std::isfinite(mixed.transparency));
  EXPECT_TRUE(std::isfinite(maxAbs(mixed.color)));
  EXPECT_LE(mixed.counters.samples, std::uint64_t(s.maxSamplesPerRay));
}

TEST(RayMarcher, EdgesAtEveryScaleStopAtCaps) {
  // kappa in {0, inf} by a hash of t's bits: an edge in every span at every scale, so a span whose
  // ends differ always has exactly one half whose ends differ, down to whatever cap stops it.
  auto noise = [](double t) {
    std::uint64_t bits;
    std::memcpy(&bits, &t, sizeof bits);
    bits *= 0x9E3779B97F4A7C15ull;
    return OpticalSample{Vec3(0.5f), (bits >> 63) ? kInf : 0.0};
  };
  std::uint64_t calls = 0;
  auto counting = [&](double t) {
    ++calls;
    return noise(t);
  };
  MarchSettings s = fixedStep(1.0);
  s.maxSubdivisionDepth = 40;
  s.transparencyThreshold = 0.01;
  s.maxSamplesPerRay = 1000;  // ~50 differing grid spans x 40 levels would need ~2000
  const Result bySamples = run({0.0, 100.0}, s, counting);
  EXPECT_TRUE(bySamples.counters.hitSampleCap);
  EXPECT_EQ(bySamples.counters.samples, 1000u);
  EXPECT_EQ(calls, bySamples.counters.samples);
  EXPECT_TRUE(std::isfinite(maxAbs(bySamples.color)));

  s.maxSubdivisionDepth = 6;
  s.maxSamplesPerRay = 1 << 20;
  const Result byDepth = run({0.0, 100.0}, s, noise);
  EXPECT_TRUE(byDepth.counters.hitDepthCap);
  EXPECT_FALSE(byDepth.counters.hitSampleCap);
  EXPECT_GT(byDepth.counters.subdivisions, 6u);
  EXPECT_LE(byDepth.counters.subdivisions, 100u * 6u);  // one chain of 6 per grid span at most

  s.maxSubdivisionDepth = 1000;  // clamped to kMaxSubdivisionDepth
  const Result clamped = run({0.0, 100.0}, s, noise);
  EXPECT_LE(clamped.counters.subdivisions, 100u * kMaxSubdivisionDepth);
  EXPECT_TRUE(clamped.counters.hitDepthCap);
}

TEST(RayMarcher, GridLargerThanBudgetStillCoversTheInterval) {
  const double kappa = 0.01;
  MarchSettings s = fixedStep(1e-3);
  s.maxSamplesPerRay = 100;  // the grid needs 10001
  const Result r = run({0.0, 10.0}, s, [&](double) { return OpticalSample{Vec3(1.0f), kappa}; });
  EXPECT_TRUE(r.counters.hitSampleCap);
  EXPECT_EQ(r.counters.samples, 100u);
  EXPECT_NEAR(r.transparency, std::exp(-kappa * 10.0), 1e-14);  // last span reaches tFar
}

TEST(RayMarcher, EarlyTerminationIsCountedAndBounded) {
  const double kappa = 2.0;
  auto sampler = [&](double) { return OpticalSample{Vec3(0.8f, 0.4f, 1.0f), kappa}; };
  const Interval interval{0.0, 20.0};
  const double exactT = std::exp(-kappa * 20.0);
  MarchSettings s = fixedStep(0.25);
  const Result full = run(interval, s, sampler);
  EXPECT_FALSE(full.counters.terminatedEarly);
  EXPECT_EQ(full.counters.samples, 81u);
  for (double cutoff : {1e-2, 1e-4, 1e-6}) {
    s.terminationTransparency = cutoff;
    const Result r = run(interval, s, sampler);
    EXPECT_TRUE(r.counters.terminatedEarly);
    EXPECT_LT(r.counters.samples, full.counters.samples);
    EXPECT_LT(r.transparency, cutoff);
    // What was dropped is at most T_stop times the brightest colour (1), T_stop < cutoff.
    EXPECT_LE(r.transparency - exactT, cutoff);
    EXPECT_LE(maxAbs(r.color - DVec3(0.8f, 0.4f, 1.0f) * (1 - exactT)), cutoff);
    EXPECT_GT(r.transparency, cutoff * std::exp(-kappa * 0.25));  // stopped at the first chance
  }
}

TEST(RayMarcher, DegenerateFarOriginStepTerminates) {
  const double kappa = 1e-3;
  auto sampler = [&](double) { return OpticalSample{Vec3(1.0f), kappa}; };
  // ulp(1e17) = 16 > step: sixteen grid indices per representable position.
  const Interval far{1e17, 1e17 + 4096};
  const Result r = run(far, fixedStep(1.0), sampler);
  EXPECT_TRUE(r.counters.degenerateStep);
  EXPECT_FALSE(r.counters.hitSampleCap);
  EXPECT_LE(r.counters.samples, 4096u / 16 + 2);
  EXPECT_NEAR(r.transparency, std::exp(-kappa * 4096), 1e-13);  // spans still tile the interval

  MarchSettings tight = fixedStep(1.0, 1e17);
  tight.maxSamplesPerRay = 1000;
  const Result capped = run({1e17, 1e17 + 1e6}, tight, sampler);
  EXPECT_TRUE(capped.counters.degenerateStep);
  EXPECT_TRUE(capped.counters.hitSampleCap);
  EXPECT_LE(capped.counters.samples, 1000u);
  EXPECT_NEAR(capped.transparency, std::exp(-kappa * 1e6), 1e-13);

  // Grid index beyond 2^53: no grid at all, one span.
  const Result huge = run({1e300, 1e300 + 1e285}, fixedStep(1.0), sampler);
  EXPECT_TRUE(huge.counters.degenerateStep);
  EXPECT_EQ(huge.counters.samples, 2u);

  for (double step : {0.0, -1.0, kNaN, kInf}) {
    const Result bad = run({0.0, 1.0}, fixedStep(step), sampler);
    EXPECT_TRUE(bad.counters.degenerateStep) << step;
    EXPECT_EQ(bad.counters.samples, 0u);
    EXPECT_EQ(bad.transparency, 1.0);
  }
  const Result unbounded = run({0.0, kInf}, fixedStep(1.0), sampler);
  EXPECT_TRUE(unbounded.counters.degenerateStep);
}

TEST(RayMarcher, EmptyIntervalsDoNothing) {
  auto sampler = [](double) { return OpticalSample{Vec3(1.0f), kInf}; };
  for (const Interval& i : {Interval{}, Interval{1.0, 1.0}, Interval{2.0, 1.0}, Interval{kNaN, 1.0}}) {
    const Result r = run(i, fixedStep(0.1), sampler);
    EXPECT_EQ(r.counters.samples, 0u);
    EXPECT_EQ(r.transparency, 1.0);
  }
}

// Riemann quadrature (vdb_render's): the grid points in (tNear, tFar], each a constant sample
// over one whole step; no end samples and no subdivision.
TEST(RayMarcher, RiemannSamplesGridPointsInHalfOpenIntervalOverWholeSteps) {
  MarchSettings s = fixedStep(0.5);
  s.riemann = true;
  s.maxSubdivisionDepth = 8;  // ignored
  const double kappa = 0.7;
  const Vec3 colour(0.2f, 0.5f, 0.9f);
  std::vector<double> at;
  const auto medium = [&](double t) {
    at.push_back(t);
    return OpticalSample{colour, kappa};
  };
  // (0.3, 2.05]: 0.5, 1.0, 1.5, 2.0; (0.5, 2.0]: tNear excluded, tFar included.
  for (const auto& [iv, expected] : {std::pair{Interval{0.3, 2.05}, std::vector<double>{0.5, 1.0, 1.5, 2.0}},
                                     std::pair{Interval{0.5, 2.0}, std::vector<double>{1.0, 1.5, 2.0}}}) {
    at.clear();
    const Result r = run(iv, s, medium);
    EXPECT_EQ(at, expected);
    EXPECT_EQ(r.counters.samples, expected.size());
    EXPECT_EQ(r.counters.subdivisions, 0u);
    const double t = std::exp(-kappa * 0.5 * double(expected.size()));
    EXPECT_NEAR(r.transparency, t, 1e-12);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.color[c], colour[c] * (1.0 - t), 1e-7);
  }
  // Splitting at a grid point gives the same composite, bit for bit.
  FrontToBack whole, split;
  RayCounters counters;
  march(Interval{0.3, 2.05}, s, medium, whole, counters);
  march(Interval{0.3, 1.0}, s, medium, split, counters);
  march(Interval{1.0, 2.05}, s, medium, split, counters);
  EXPECT_EQ(whole.transparency(), split.transparency());
  EXPECT_EQ(whole.color(), split.color());
}

TEST(RayMarcher, RiemannTerminatesEarly) {
  MarchSettings s = fixedStep(1.0);
  s.riemann = true;
  s.terminationTransparency = 0.05;
  const Result r = run(Interval{0.0, 100.0}, s, [](double) { return OpticalSample{Vec3(1.0f), 1.0}; });
  EXPECT_TRUE(r.counters.terminatedEarly);
  EXPECT_EQ(r.counters.samples, 3u);  // T = e^-3 = 0.0498 < 0.05 after the third sample
}

}  // namespace
}  // namespace mfrt::core
