// Tests for FrontToBack: hand-computed eq. (2-3) values, exact opacity, agreement with the
// back-to-front over operator on stacks that include t = 0 and t = 1, and a million thin samples
// that a float accumulator could not add up.
#include "core/front_to_back.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace mfrt::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

OpticalSample sample(Vec3 color, double extinction) { return OpticalSample{color, extinction}; }

TEST(FrontToBack, MatchesHandComputedBlending) {
  // Opacities 1/2, 1/4, 3/4 over unit lengths (kappa = -ln t), colours red, green, blue.
  // eq. (2): T = 1/2 * 3/4 * 1/4 = 3/32. eq. (3): C = (1/2, 1/4 * 1/2, 3/4 * 3/8).
  FrontToBack acc;
  acc.composite(sample({1, 0, 0}, std::log(2.0)), 1.0);
  acc.composite(sample({0, 1, 0}, -std::log(0.75)), 1.0);
  acc.composite(sample({0, 0, 1}, std::log(4.0)), 1.0);
  EXPECT_NEAR(acc.transparency(), 3.0 / 32.0, 4 * kEps);
  EXPECT_NEAR(acc.logTransparency(), std::log(3.0 / 32.0), 8 * kEps);
  EXPECT_NEAR(acc.opacity(), 29.0 / 32.0, 4 * kEps);
  EXPECT_NEAR(acc.color().x, 0.5, 4 * kEps);
  EXPECT_NEAR(acc.color().y, 0.125, 4 * kEps);
  EXPECT_NEAR(acc.color().z, 0.28125, 4 * kEps);
}

TEST(FrontToBack, LengthRescalesOpacityByEq21) {
  // One sample of opacity a per unit held over length m has opacity f_m(a) = 1 - (1-a)^m.
  FrontToBack acc;
  acc.composite(sample({1, 1, 1}, std::log(2.0)), 3.0);  // a = 1/2, m = 3: f = 7/8
  EXPECT_NEAR(acc.transparency(), 1.0 / 8.0, 4 * kEps);
  EXPECT_NEAR(acc.color().x, 7.0 / 8.0, 4 * kEps);
}

TEST(FrontToBack, OpaqueSampleGivesExactlyZeroTransparency) {
  FrontToBack acc;
  acc.composite(sample({0.5f, 0.25f, 1}, 0.3), 1.0);
  const double tBefore = acc.transparency();
  acc.composite(sample({1, 1, 1}, kInf), 0.5);
  EXPECT_EQ(acc.transparency(), 0.0);
  EXPECT_EQ(acc.logTransparency(), -kInf);
  EXPECT_EQ(acc.opacity(), 1.0);
  EXPECT_NEAR(acc.color().x, 0.5 * (1 - tBefore) + tBefore, 4 * kEps);
  const DVec3 c = acc.color();
  for (int i = 0; i < 10; ++i) acc.composite(sample({1, 1, 1}, i % 2 ? kInf : 2.0), 1.0);
  EXPECT_TRUE(std::isfinite(acc.color().x) && std::isfinite(acc.color().y) &&
              std::isfinite(acc.color().z));
  EXPECT_EQ(acc.color(), c);  // nothing shows behind an opaque sample
  EXPECT_EQ(acc.transparency(), 0.0);
}

TEST(FrontToBack, EmptyAndInvalidSegmentsAreNoOps) {
  FrontToBack acc;
  acc.composite(sample({1, 1, 1}, kInf), 0.0);  // inf * 0 must not make NaN or opacity
  acc.composite(sample({1, 1, 1}, 5.0), 0.0);
  acc.composite(sample({1, 1, 1}, std::numeric_limits<double>::quiet_NaN()), 1.0);
  acc.composite(sample({1, 1, 1}, -2.0), 1.0);  // no gain
  acc.composite(sample({1, 1, 1}, 0.0), 1.0);
  EXPECT_EQ(acc.transparency(), 1.0);
  EXPECT_EQ(acc.logTransparency(), 0.0);
  EXPECT_EQ(acc.color(), DVec3(0.0));
}

TEST(FrontToBack, EqualsBackToFrontOverOperator) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int opaque = 0;
  int transparent = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 64;
    std::vector<OpticalSample> stack(n);
    std::vector<double> lengths(n);
    for (int i = 0; i < n; ++i) {
      const double r = unit(rng);
      // about 1 in 8 fully transparent (t = 1), 1 in 16 fully opaque (t = 0)
      const double kappa = r < 0.125 ? 0.0 : r < 0.1875 ? kInf : -std::log(1e-3 + 0.998 * unit(rng));
      opaque += std::isinf(kappa);
      transparent += kappa == 0.0;
      stack[i] = sample(Vec3(float(unit(rng)), float(unit(rng)), float(unit(rng))), kappa);
      lengths[i] = 0.05 + unit(rng);
    }
    FrontToBack acc;
    for (int i = 0; i < n; ++i) acc.composite(stack[i], lengths[i]);
    // Over operator from the back: C = c a + (1 - a) C_behind.
    DVec3 back(0.0);
    double tBack = 1.0;
    for (int i = n - 1; i >= 0; --i) {
      const double logT = -stack[i].extinction * lengths[i];
      const double a = -std::expm1(logT);
      const double t = std::exp(logT);
      back = DVec3(stack[i].color) * a + t * back;
      tBack *= t;
    }
    const double tolerance = 4 * n * kEps;  // one rounding per operation per sample
    EXPECT_NEAR(acc.transparency(), tBack, tolerance) << trial;
    EXPECT_NEAR(acc.color().x, back.x, tolerance) << trial;
    EXPECT_NEAR(acc.color().y, back.y, tolerance) << trial;
    EXPECT_NEAR(acc.color().z, back.z, tolerance) << trial;
  }
  EXPECT_GT(opaque, 0);  // the stacks did contain t = 0 and t = 1
  EXPECT_GT(transparent, 0);
}

TEST(FrontToBack, MillionThinSamplesMatchAnalytic) {
  // t = 1 - 1e-7 per sample: in float, 1 - 1e-7 rounds to 1 - 1.19e-7 and T drifts by percent.
  const int n = 1000000;
  const double kappa = -std::log1p(-1e-7);
  FrontToBack acc;
  for (int i = 0; i < n; ++i) acc.composite(sample({0.25f, 0.5f, 1.0f}, kappa), 1.0);
  const double expectedT = std::exp(n * std::log1p(-1e-7));  // about e^-0.1
  // The brief asks for 1e-4; double accumulation does much better (n roundings of ~1e-16).
  EXPECT_NEAR(acc.transparency(), expectedT, 1e-9);
  EXPECT_NEAR(acc.logTransparency(), n * std::log1p(-1e-7), 1e-9);
  EXPECT_NEAR(acc.color().x, 0.25 * (1 - expectedT), 1e-9);
  EXPECT_NEAR(acc.color().z, 1.00 * (1 - expectedT), 1e-9);
}

TEST(FrontToBack, ResetStartsANewRay) {
  FrontToBack acc;
  acc.composite(sample({1, 1, 1}, kInf), 1.0);
  acc.reset();
  EXPECT_EQ(acc.transparency(), 1.0);
  EXPECT_EQ(acc.logTransparency(), 0.0);
  EXPECT_EQ(acc.color(), DVec3(0.0));
}

}  // namespace
}  // namespace mfrt::core
