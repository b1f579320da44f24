// The opacity-weighted depth and normal of one ray (core/depth_normal_accumulator.h), against
// closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "core/depth_normal_accumulator.h"

namespace mfrt::core {
namespace {

/// Opacity-weighted depth of a uniform slab [t0, t0 + L] of extinction kappa:
/// int t kappa e^{-kappa (t - t0)} dt / (1 - e^{-kappa L}) = t0 + 1/kappa - L e^{-kappa L} / (1 - e^{-kappa L}).
double slabDepth(double t0, double length, double kappa) {
  const double t = std::exp(-kappa * length);
  return t0 + 1.0 / kappa - length * t / (1.0 - t);
}

TEST(DepthNormalAccumulator, StepCentroidIsContinuousAcrossItsSeriesBranch) {
  EXPECT_DOUBLE_EQ(uniformStepCentroid(0.0), 0.5);
  EXPECT_DOUBLE_EQ(uniformStepCentroid(std::numeric_limits<double>::infinity()), 0.0);
  // Both branches at the switch, 1e-3: the series' dropped term x^3/720 is ~1e-12.
  const double x = 1e-3;
  EXPECT_NEAR(0.5 - x / 12.0, 1.0 / x - 1.0 / std::expm1(x), 1e-11);
  // m(x) = 1/x - 1/(e^x - 1) falls monotonically from 1/2 towards 0.
  double previous = 0.5;
  for (double v : {1e-4, 1e-2, 0.1, 1.0, 10.0, 100.0}) {
    EXPECT_LT(uniformStepCentroid(v), previous) << v;
    previous = uniformStepCentroid(v);
  }
  EXPECT_NEAR(uniformStepCentroid(100.0), 0.01, 1e-12);
}

TEST(DepthNormalAccumulator, UniformSlabDepthIsExactForAnyNumberOfSteps) {
  const double t0 = 4.5, length = 1.0;
  for (double kappa : {0.01, 0.7, 3.0, 40.0})
    for (int steps : {1, 3, 50}) {
      DepthNormalAccumulator acc;
      double transparency = 1.0;
      const double d = length / steps;
      for (int i = 0; i < steps; ++i)
        transparency *= acc.addUniformStep(transparency, t0 + i * d, d, kappa, DVec3(0, 0, 1));
      EXPECT_NEAR(acc.depth(), slabDepth(t0, length, kappa), 1e-12 * t0) << kappa << " " << steps;
      EXPECT_NEAR(acc.weight(), -std::expm1(-kappa * length), 1e-14) << kappa << " " << steps;
      EXPECT_NEAR(transparency, std::exp(-kappa * length), 1e-14);
      EXPECT_EQ(acc.normal(), DVec3(0, 0, 1));
    }
}

TEST(DepthNormalAccumulator, OpaqueSurfaceInFrontGivesItsOwnDepthAndNormal) {
  DepthNormalAccumulator acc;
  acc.add(1.0, 3.0, DVec3(0, 1, 0));
  acc.add(0.0, 9.0, DVec3(1, 0, 0));  // behind it: no weight
  EXPECT_EQ(acc.depth(), 3.0);
  EXPECT_EQ(acc.normal(), DVec3(0, 1, 0));
  // Half-transparent layer over an opaque one: weights 1/2 and 1/2.
  DepthNormalAccumulator two;
  two.add(0.5, 2.0, DVec3(0, 0, 1));
  two.add(0.5, 4.0, DVec3(0, 1, 0));
  EXPECT_DOUBLE_EQ(two.depth(), 3.0);
  EXPECT_NEAR(two.normal().y, std::sqrt(0.5), 1e-15);
  // Nothing seen: depth +inf, no normal.
  const DepthNormalAccumulator none;
  EXPECT_TRUE(std::isinf(none.depth()));
  EXPECT_EQ(none.normal(), DVec3(0.0));
}

}  // namespace
}  // namespace mfrt::core
