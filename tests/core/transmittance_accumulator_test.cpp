// The shadow-ray accumulator (core/transmittance_accumulator.h) against FrontToBack on the
// same spans: the same T to rounding, the same clamps (NaN, negative, infinite extinction),
// and the same early termination through core::march.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/front_to_back.h"
#include "core/ray_marcher.h"
#include "core/transmittance_accumulator.h"

namespace mfrt::core {
namespace {

TEST(TransmittanceAccumulator, SameTransparencyAsFrontToBack) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int ray = 0; ray < 200; ++ray) {
    FrontToBack full;
    TransmittanceAccumulator depth;
    OpticalSample a{Vec3(0.5f), 3.0 * u(rng)};
    for (int span = 0; span < 60; ++span) {
      const OpticalSample b{Vec3(float(u(rng))), 3.0 * u(rng) * u(rng)};
      const double length = 0.05 * u(rng);
      if (span % 7 == 3) {
        full.composite(b, length);
        depth.composite(b, length);
      } else {
        full.compositeLinearSpan(a, b, length);
        depth.compositeLinearSpan(a, b, length);
      }
      a = b;
    }
    EXPECT_NEAR(depth.transparency(), full.transparency(), 1e-14 * full.transparency() + 1e-300) << ray;
    EXPECT_NEAR(-depth.opticalDepth(), full.logTransparency(), 1e-12) << ray;
  }
}

TEST(TransmittanceAccumulator, NanNegativeAndInfiniteExtinctionAsFrontToBack) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const OpticalSample good{Vec3(1.0f), 2.0}, bad{Vec3(1.0f), nan}, negative{Vec3(1.0f), -5.0},
      opaque{Vec3(1.0f), inf};
  for (const OpticalSample& other : {bad, negative, opaque}) {
    FrontToBack full;
    TransmittanceAccumulator depth;
    full.compositeLinearSpan(good, other, 0.1);
    depth.compositeLinearSpan(good, other, 0.1);
    full.composite(other, 0.1);
    depth.composite(other, 0.1);
    EXPECT_DOUBLE_EQ(depth.transparency(), full.transparency()) << other.extinction;
  }
}

TEST(TransmittanceAccumulator, MarchTerminatesWhereFrontToBackDoes) {
  MarchSettings settings;
  settings.step = 0.1;
  settings.terminationTransparency = 1e-3;
  const auto sampler = [](double t) { return OpticalSample{Vec3(1.0f), 0.5 + t}; };
  FrontToBack full;
  TransmittanceAccumulator depth;
  RayCounters a, b;
  march<false>(Interval{0.0, 100.0}, settings, sampler, full, a);
  march<false>(Interval{0.0, 100.0}, settings, sampler, depth, b);
  EXPECT_TRUE(a.terminatedEarly);
  EXPECT_TRUE(b.terminatedEarly);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_LT(depth.transparency(), 1e-3);
  EXPECT_NEAR(depth.transparency(), full.transparency(), 1e-15);
}

}  // namespace
}  // namespace mfrt::core
