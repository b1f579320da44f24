// Issue 9, "Numerics" (cases 1-8): the compositor's hard cases, each a TEST with the stated
// expectation. Where a unit test in tests/core already covers a case it is named here rather
// than duplicated; what those do not pin down is tested below. Case 9 (the tensor filter) waits
// for its feature. Index: tests/hardcases/README.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/alpha_correction.h"
#include "core/front_to_back.h"
#include "core/parallel.h"
#include "core/ray_marcher.h"

namespace mfrt::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> hardTransparencies() {
  std::vector<double> t = {0.0, 4.9e-324, 1e-310, double(FLT_TRUE_MIN), 1e-45, 1e-38,
                           double(FLT_MIN), 1e-30, 1e-10, 1e-3, 0.5, 0.9, 1.0 - 1e-7,
                           1.0 - std::ldexp(1.0, -24), 1.0 - 1e-12, 1.0};
  return t;
}
std::vector<double> hardRates() {
  std::vector<double> m;
  for (double e = -6; e <= 6; e += 0.5) m.push_back(std::pow(10.0, e));
  return m;
}

// Case 1. Covered in part by AlphaCorrection.MatchesLongDoubleReferenceInDouble/InFloat and
// DenormalOpacityKeepsGmExact (tests/core/alpha_correction_test.cpp); here the exact
// grid of t, in double and float.
TEST(HardNumerics, Case01GmFromTransparencyIsFiniteNonNegativeWithExactLimits) {
  for (double t : hardTransparencies())
    for (double m : hardRates()) {
      const double g = gmFromT(t, m);
      EXPECT_TRUE(std::isfinite(g) && g >= 0.0) << "t=" << t << " m=" << m << " g=" << g;
      const float gf = gmFromT(float(t), float(m));
      EXPECT_TRUE(std::isfinite(gf) && gf >= 0.0f) << "float t=" << t << " m=" << m;
    }
  for (double m : hardRates()) {
    EXPECT_DOUBLE_EQ(gmFromT(1.0, m), m) << "g_m(a=0) = m";   // a = 0
    EXPECT_DOUBLE_EQ(gm(0.0, m), m);
    EXPECT_EQ(gmFromT(0.0, m), 1.0) << "g_m(a=1) = 1";        // a = 1
    EXPECT_EQ(gm(1.0, m), 1.0);
    EXPECT_FLOAT_EQ(gmFromT(1.0f, float(m)), float(m));
    EXPECT_EQ(gmFromT(0.0f, float(m)), 1.0f);
  }
}

// Case 2. Covered by AlphaCorrection.NeverNaN, OpaqueStaysOpaque, ZeroRateIsNoOp; the corner
// grid a in {0, 1} x m in {0, tiny, huge} in one place.
TEST(HardNumerics, Case02AlphaCorrectionAtOpacityZeroAndOne) {
  for (double m : {0.0, 4.9e-324, 1e-300, 1e-12, 1.0, 1e12, 1e300, kInf}) {
    for (double a : {0.0, 1.0}) {
      const double f = alphaCorrect(a, m), g = gm(a, m);
      EXPECT_FALSE(std::isnan(f) || std::isnan(g)) << "a=" << a << " m=" << m;
      EXPECT_FALSE(std::isnan(alphaCorrect(float(a), float(m))));
      EXPECT_FALSE(std::isnan(gm(float(a), float(m))));
    }
    if (m > 0.0) {
      EXPECT_EQ(alphaCorrect(1.0, m), 1.0) << "a = 1 stays 1, m=" << m;
      EXPECT_EQ(alphaCorrect(0.0, m), 0.0);
    }
  }
  for (double a : {0.0, 1e-300, 0.3, 1.0}) EXPECT_EQ(alphaCorrect(a, 0.0), 0.0) << "m = 0 no-op";
  FrontToBack acc;  // m = 0 at the compositor: a zero-length segment changes nothing
  acc.composite({Vec3(1.0f), 5.0}, 0.0);
  EXPECT_EQ(acc.transparency(), 1.0);
  EXPECT_EQ(acc.color(), DVec3(0.0));
}

// Case 3. RayMarcher.HomogeneousSlabIsExactAtEveryStep covers unit scale; here h, h/2, h/7 and
// adaptive, with the whole slab (lengths x s, extinction / s) scaled by 1e-6 and 1e6.
TEST(HardNumerics, Case03HomogeneousSlabExactAtEveryStepAndScale) {
  const double sigma = 1.7, length = 2.3;
  const double expected = std::exp(-sigma * length);
  for (double s : {1e-6, 1.0, 1e6}) {
    const double kappa = sigma / s;
    const auto sampler = [&](double) { return OpticalSample{Vec3(1.0f), kappa}; };
    for (int variant = 0; variant < 4; ++variant) {
      MarchSettings ms;
      const double h = 0.1 * s;
      ms.step = variant == 1 ? h / 2 : variant == 2 ? h / 7 : h;
      ms.phaseOrigin = 0.013 * s;
      ms.terminationTransparency = 0.0;
      if (variant == 3) {
        ms.maxSubdivisionDepth = 6;
        ms.transparencyThreshold = 0.0;
      }
      FrontToBack acc;
      RayCounters c;
      march({0.37 * s, (0.37 + length) * s}, ms, sampler, acc, c);
      EXPECT_NEAR(acc.transparency() / expected, 1.0, 1e-4)
          << "scale " << s << " variant " << variant;
      EXPECT_FALSE(c.degenerateStep);
    }
  }
}

// Case 4. FrontToBack.OpaqueSampleGivesExactlyZeroTransparency; plus the zero-length segment
// (ln t = -inf * 0 would be NaN) and an opaque sample inside a march.
TEST(HardNumerics, Case04OpaqueVoxelGivesExactlyZeroAndFiniteColour) {
  FrontToBack acc;
  acc.composite({Vec3(0.5f), 0.3}, 1.0);
  acc.composite({Vec3(1.0f), kInf}, 0.0);  // zero-length: no-op, no NaN
  EXPECT_GT(acc.transparency(), 0.0);
  EXPECT_TRUE(std::isfinite(acc.color().x));
  acc.composite({Vec3(1.0f), kInf}, 1e-300);
  EXPECT_EQ(acc.transparency(), 0.0);
  EXPECT_EQ(acc.logTransparency(), -kInf);
  EXPECT_TRUE(std::isfinite(acc.color().x) && std::isfinite(acc.color().y));
  acc.composite({Vec3(1.0f), 2.0}, 1.0);  // nothing passes an opaque sample
  EXPECT_EQ(acc.transparency(), 0.0);
  EXPECT_TRUE(std::isfinite(acc.color().z));

  FrontToBack m;
  RayCounters c;
  MarchSettings ms;
  ms.step = 0.25;
  march({0.0, 2.0}, ms, [](double t) { return OpticalSample{Vec3(1.0f), t > 1.0 ? kInf : 0.1}; }, m, c);
  EXPECT_EQ(m.transparency(), 0.0);
  EXPECT_TRUE(std::isfinite(m.color().x));
}

// Case 5. FrontToBack.EqualsBackToFrontOverOperator uses generic samples; here random stacks
// that contain t = 0 and t = 1 exactly, within n eps.
TEST(HardNumerics, Case05FrontToBackEqualsBackToFrontWithOpaqueAndClearSamples) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + int(rng() % 60);
    std::vector<double> t(n);
    std::vector<double> c(n);
    for (int i = 0; i < n; ++i) {
      const int kind = int(rng() % 5);
      t[i] = kind == 0 ? 0.0 : kind == 1 ? 1.0 : u(rng);
      c[i] = u(rng);
    }
    FrontToBack acc;
    for (int i = 0; i < n; ++i)
      acc.composite({Vec3(float(c[i])), t[i] == 0.0 ? kInf : -std::log(t[i])}, 1.0);
    double cb = 0.0, tb = 1.0;  // back to front: C = c a + (1 - a) C_behind
    for (int i = n - 1; i >= 0; --i) {
      const double ti = t[i] == 0.0 ? 0.0 : std::exp(std::log(t[i]));
      cb = double(float(c[i])) * (1.0 - ti) + ti * cb;
      tb *= ti;
    }
    const double tol = 4.0 * n * std::numeric_limits<double>::epsilon();
    EXPECT_NEAR(acc.color().x, cb, tol) << "trial " << trial;
    EXPECT_NEAR(acc.transparency(), tb, tol) << "trial " << trial;
    if (std::count(t.begin(), t.end(), 0.0) > 0) {
      EXPECT_EQ(acc.transparency(), 0.0);
    }
  }
}

// Case 6 is FrontToBack.MillionThinSamplesMatchAnalytic (tests/core/front_to_back_test.cpp);
// here the same through the marcher: 10^6 steps of t = 1 - 1e-7 each.
TEST(HardNumerics, Case06MillionThinStepsMatchAnalytic) {
  MarchSettings ms;
  ms.step = 1.0;
  ms.terminationTransparency = 0.0;
  ms.maxSamplesPerRay = 4 << 20;
  const double kappa = -std::log1p(-1e-7);
  FrontToBack acc;
  RayCounters c;
  march({0.0, 1e6}, ms, [&](double) { return OpticalSample{Vec3(1.0f), kappa}; }, acc, c);
  EXPECT_NEAR(acc.transparency(), std::exp(-0.1 * (1.0 + 0.05e-6)), 1e-4);
  EXPECT_NEAR(acc.transparency(), std::pow(1.0 - 1e-7, 1e6), 1e-4);
  EXPECT_NEAR(acc.color().x, 1.0 - acc.transparency(), 1e-4);
}

// Case 7. T driven far below FLT_MIN (and below DBL_MIN, into double denormals) with FTZ/DAZ
// on and off on this thread: the same output to 1/255. The sampler computes in float, as a
// decoder does, so FTZ changes its intermediate results too. Early termination's error bound:
// RayMarcher.EarlyTerminationIsCountedAndBounded.
TEST(HardNumerics, Case07TransparencyBelowFltMinSameWithAndWithoutFlushToZero) {
  const auto run = [](bool ftz) {
    const bool before = flushDenormalsToZero();
    setFlushDenormalsToZero(ftz);
    EXPECT_EQ(flushDenormalsToZero(), ftz);
    MarchSettings ms;
    ms.step = 0.5;
    ms.terminationTransparency = 0.0;  // keep marching into the denormals
    FrontToBack acc;
    RayCounters c;
    volatile float tiny = 1e-39f;  // a float denormal, flushed under DAZ
    march({0.0, 800.0}, ms,
          [&](double t) {
            const float wobble = tiny * float(t);  // denormal arithmetic in the sampler
            return OpticalSample{Vec3(0.25f + wobble), 2.0 + double(wobble)};
          },
          acc, c);
    setFlushDenormalsToZero(before);
    struct Out { double r, a, t; float tf; };
    return Out{acc.color().x, acc.opacity(), acc.transparency(), float(acc.transparency())};
  };
  const auto on = run(true), off = run(false);
  EXPECT_LT(off.t, DBL_MIN);  // really below both float and double normal range
  EXPECT_NEAR(on.r, off.r, 1.0 / 255.0);
  EXPECT_NEAR(on.a, off.a, 1.0 / 255.0);
  EXPECT_NEAR(double(on.tf), double(off.tf), 1.0 / 255.0);
  EXPECT_TRUE(std::isfinite(on.r) && std::isfinite(off.r));
}

// Case 8. RayMarcher.EdgesAtEveryScaleStopAtCaps and NaNExtinctionNeverRefinesAndIsTransparent
// cover it; here both at the deepest cap with epsilon 0: a discontinuity refines to the cap and
// stops; a NaN neighbour never refines at all.
TEST(HardNumerics, Case08SubdivisionStopsAtCapsAndNeverRefinesOnNaN) {
  MarchSettings ms;
  ms.step = 1.0;
  ms.maxSubdivisionDepth = kMaxSubdivisionDepth;
  ms.transparencyThreshold = 0.0;
  ms.terminationTransparency = 0.0;
  {
    FrontToBack acc;
    RayCounters c;
    march({0.0, 4.0}, ms, [](double t) { return OpticalSample{Vec3(1.0f), t < 1.7 ? 0.0 : 3.0}; },
          acc, c);
    EXPECT_TRUE(c.hitDepthCap);
    EXPECT_LE(c.subdivisions, std::uint64_t(4 * (kMaxSubdivisionDepth + 2)));
    EXPECT_NEAR(acc.transparency(), std::exp(-3.0 * 2.3), 1e-9);
  }
  {
    FrontToBack acc;
    RayCounters c;
    march({0.0, 4.0}, ms, [](double t) { return OpticalSample{Vec3(1.0f), t < 1.7 ? kNaN : 0.5}; },
          acc, c);
    EXPECT_LE(c.subdivisions, 8u);  // only the genuine 0.5-vs-0.5 spans: none; NaN none
    EXPECT_TRUE(std::isfinite(acc.transparency()));
    EXPECT_LE(acc.transparency(), 1.0);
  }
}

// Case 9 (tensor filter) waits for the tensor-field pixel filter (ARCHITECTURE.md step 5).

}  // namespace
}  // namespace mfrt::core
