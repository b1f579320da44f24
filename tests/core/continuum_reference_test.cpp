// Tests for integrateContinuum: it must reach the eq. (18) value on analytic media, say when it
// did, and not claim convergence when the level budget runs out.
#include "core/continuum_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace mfrt::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(ContinuumReference, ConstantExtinctionIsExact) {
  const double kappa = 1.3;
  auto sampler = [&](double) { return OpticalSample{Vec3(0.25f, 0.5f, 1.0f), kappa}; };
  const ContinuumResult r = integrateContinuum({1.0, 3.5}, sampler, 0.5);
  EXPECT_TRUE(r.converged);
  // No halving changes anything, but convergence needs two small changes in a row.
  EXPECT_EQ(r.levels, 2);
  EXPECT_EQ(r.step, 0.125);
  EXPECT_NEAR(r.transparency, std::exp(-kappa * 2.5), 1e-14);
  EXPECT_NEAR(r.color.z, 1.0 - std::exp(-kappa * 2.5), 1e-14);
}

TEST(ContinuumReference, LinearExtinctionAndColourMatchAnalytic) {
  // kappa(s) = k0 + k1 s, colour c(s) = c0 + c1 s on s in [0, L]:
  // T = exp(-(k0 L + k1 L^2/2)) (eq. 18), C = c0 - c(L) T + c1 int_0^L T ds.
  const double k0 = 0.4, k1 = 0.5, L = 3.0, c0 = 0.1, c1 = 0.3;
  auto sampler = [&](double t) { return OpticalSample{Vec3(float(c0 + c1 * t)), k0 + k1 * t}; };
  const double T = std::exp(-(k0 * L + 0.5 * k1 * L * L));
  const double z0 = std::sqrt(0.5 * k1) * (k0 / k1);
  const double z1 = std::sqrt(0.5 * k1) * (L + k0 / k1);
  const double integralT = std::exp(k0 * k0 / (2 * k1)) * std::sqrt(2 / k1) * 0.5 *
                           std::sqrt(kPi) * (std::erf(z1) - std::erf(z0));
  const double C = c0 - (c0 + c1 * L) * T + c1 * integralT;
  const ContinuumResult r = integrateContinuum({0.0, L}, sampler, 1.0, 1e-7);
  EXPECT_TRUE(r.converged);
  // Colour (not emission) linear: the leaf is second order here, several halvings are needed.
  EXPECT_GT(r.levels, 3);
  EXPECT_LT(r.levels, 16);
  EXPECT_NEAR(r.transparency, T, 1e-14);  // trapezoidal ln T is exact for linear kappa
  // At convergence the remaining error of a second-order sequence is ~ (last change) / 3,
  // plus the float rounding of the sampler's colour (~3e-8).
  EXPECT_NEAR(r.color.x, C, 1e-7);
}

TEST(ContinuumReference, ReportsNonConvergence) {
  // A jump in kappa converges only to first order; two levels cannot reach 1e-9.
  auto sampler = [](double t) { return OpticalSample{Vec3(1.0f), t > 1.2345 ? 3.0 : 0.0}; };
  const ContinuumResult r = integrateContinuum({0.0, 3.0}, sampler, 1.0, 1e-9, 2);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.levels, 2);
  EXPECT_EQ(r.step, 0.25);
  // Still the eq. (18) direction: more levels, closer to exp(-3 (3 - 1.2345)).
  const double exact = std::exp(-3.0 * (3.0 - 1.2345));
  const ContinuumResult finer = integrateContinuum({0.0, 3.0}, sampler, 1.0, 1e-9, 12);
  EXPECT_LT(std::abs(finer.transparency - exact), std::abs(r.transparency - exact));
  EXPECT_LT(std::abs(finer.transparency - exact), 1e-3);
}

TEST(ContinuumReference, OpaqueMediumReachesZeroUnlikeEq19) {
  // a = 1 per unit length (kappa = inf): eq. (18) gives T = 0; eq. (19) would give exp(-L).
  auto sampler = [](double t) {
    return OpticalSample{Vec3(1.0f), t >= 1.0 ? std::numeric_limits<double>::infinity() : 0.0};
  };
  const ContinuumResult r = integrateContinuum({0.0, 2.0}, sampler, 0.5);
  EXPECT_EQ(r.transparency, 0.0);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.color.x, 1.0, 1e-15);
}

}  // namespace
}  // namespace mfrt::core
