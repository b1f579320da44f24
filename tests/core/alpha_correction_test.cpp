// Tests for eq. (21) and (26): every overload against a long-double reference over opacities
// from 0 through denormals to 1 and rates from 1e-6 to 1e6, plus the algebra the compositor
// relies on (k sub-steps of f_{1/k} make one step, f_m o f_n = f_{mn}) and the no-op cases.
#include "core/alpha_correction.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

namespace mfrt::core {
namespace {

/// Opacities: 0, denormals, a log grid up to 1/2, then 1 - (log grid), ending at 1.
std::vector<double> opacityGrid() {
  std::vector<double> a = {0.0,  std::numeric_limits<double>::denorm_min(), 1e-320, 1e-310,
                           DBL_MIN, 1.0 - 1e-7, 1.0 - std::ldexp(1.0, -24),
                           1.0 - std::ldexp(1.0, -53), 1.0};
  for (int e = -300; e <= 0; e += 7) a.push_back(0.5 * std::pow(10.0, e));
  for (int e = -16; e <= -1; ++e) a.push_back(1.0 - std::pow(10.0, e));
  return a;
}

/// Rates m: log grid over [1e-6, 1e6], both ends included, plus 1/3 and 1.
std::vector<double> rateGrid() {
  std::vector<double> m = {1.0 / 3.0, 1.0};
  for (int i = 0; i <= 48; ++i) m.push_back(std::pow(10.0, -6.0 + 0.25 * i));
  return m;
}

long double refF(long double a, long double m) { return -expm1l(m * log1pl(-a)); }
long double refG(long double a, long double m) { return a == 0.0L ? m : refF(a, m) / a; }
long double refFFromLog(long double logT, long double m) { return -expm1l(m * logT); }
long double refGFromLog(long double logT, long double m) {
  const long double a = -expm1l(logT);
  return a == 0.0L ? m : refFFromLog(logT, m) / a;
}

/// |value - ref| within `relative` of ref, or within `absolute` (rounding of a denormal result).
::testing::AssertionResult close(double value, long double ref, double relative, double absolute,
                                 double a, double m) {
  if (!std::isfinite(value)) {
    return ::testing::AssertionFailure() << "non-finite " << value << " at a=" << a << " m=" << m;
  }
  const long double error = std::fabs(static_cast<long double>(value) - ref);
  if (error <= relative * std::fabs(ref) || error <= absolute) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "value " << value << " ref " << static_cast<double>(ref)
                                       << " rel.err " << static_cast<double>(error / ref)
                                       << " at a=" << a << " (1-a=" << 1.0 - a << ") m=" << m;
}

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDoubleRel = 1e-12;
constexpr double kFloatRel = 1e-6;
constexpr double kDoubleAbs = std::numeric_limits<double>::denorm_min();
constexpr double kFloatAbs = std::numeric_limits<float>::denorm_min();

TEST(AlphaCorrection, MatchesLongDoubleReferenceInDouble) {
  for (double a : opacityGrid()) {
    for (double m : rateGrid()) {
      // f_m may be denormal (m a < DBL_MIN) and then carries an absolute error of one denormal;
      // g_m lies in [min(m,1), max(m,1)] and must keep full relative precision everywhere.
      EXPECT_TRUE(close(alphaCorrect(a, m), refF(a, m), kDoubleRel, kDoubleAbs, a, m));
      EXPECT_TRUE(close(gm(a, m), refG(a, m), kDoubleRel, 0.0, a, m));
    }
  }
}

TEST(AlphaCorrection, FromTransparencyMatchesReferenceInDouble) {
  std::vector<double> ts = opacityGrid();  // reuse as transparencies: covers t -> 0 and t -> 1
  for (double t : ts) {
    for (double m : rateGrid()) {
      const long double logT = t > 0.0 ? logl(static_cast<long double>(t)) : -kInf;
      EXPECT_TRUE(close(alphaCorrectFromT(t, m), refFFromLog(logT, m), kDoubleRel, kDoubleAbs, t, m));
      EXPECT_TRUE(close(gmFromT(t, m), refGFromLog(logT, m), kDoubleRel, 0.0, t, m));
    }
  }
}

TEST(AlphaCorrection, FromLogTransparencyMatchesReferenceInDouble) {
  std::vector<double> logs = {0.0, -std::numeric_limits<double>::denorm_min(), -1e-310, -1e-200,
                              -1e-16, -1e-7, -0.5, -1.0, -30.0, -745.0, -1e10,
                              -std::numeric_limits<double>::infinity()};
  for (double l : logs) {
    for (double m : rateGrid()) {
      EXPECT_TRUE(close(alphaCorrectFromLogT(l, m), refFFromLog(l, m), kDoubleRel, kDoubleAbs, l, m));
      EXPECT_TRUE(close(gmFromLogT(l, m), refGFromLog(l, m), kDoubleRel, 0.0, l, m));
    }
  }
}

TEST(AlphaCorrection, MatchesLongDoubleReferenceInFloat) {
  std::vector<float> as = {0.0f, std::numeric_limits<float>::denorm_min(), 1e-40f, FLT_MIN,
                           1.0f - 1e-7f, 1.0f - std::ldexp(1.0f, -24), 1.0f};
  for (int e = -37; e <= 0; ++e) as.push_back(0.5f * std::pow(10.0f, float(e)));
  for (int e = -7; e <= -1; ++e) as.push_back(1.0f - std::pow(10.0f, float(e)));
  for (float a : as) {
    for (double md : rateGrid()) {
      const float m = static_cast<float>(md);
      // Reference from the float inputs themselves: float rounding of a is not the function's error.
      EXPECT_TRUE(close(alphaCorrect(a, m), refF(a, m), kFloatRel, kFloatAbs, a, m));
      EXPECT_TRUE(close(gm(a, m), refG(a, m), kFloatRel, 0.0, a, m));
      const float t = a;  // as transparency
      const long double logT = t > 0.0f ? logl(t) : -kInf;
      EXPECT_TRUE(close(alphaCorrectFromT(t, m), refFFromLog(logT, m), kFloatRel, kFloatAbs, t, m));
      EXPECT_TRUE(close(gmFromT(t, m), refGFromLog(logT, m), kFloatRel, 0.0, t, m));
      const float l = -a * 50.0f;  // as ln t, down to -50
      EXPECT_TRUE(close(gmFromLogT(l, m), refGFromLog(l, m), kFloatRel, 0.0, l, m));
      EXPECT_TRUE(close(alphaCorrectFromLogT(l, m), refFFromLog(l, m), kFloatRel, kFloatAbs, l, m));
    }
  }
}

TEST(AlphaCorrection, DenormalOpacityKeepsGmExact) {
  // Where f_m = m a underflows, f_m / a would be 0 or inaccurate; g_m must still be m.
  const double a = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(gm(a, 1e-6), 1e-6);
  EXPECT_EQ(gm(a, 0.25), 0.25);
  EXPECT_EQ(gm(std::numeric_limits<float>::denorm_min(), 1e-6f), 1e-6f);
  EXPECT_EQ(gm(0.0, 3.0), 3.0);  // the limit a -> 0
}

TEST(AlphaCorrection, KSubstepsOfOneOverKEqualOneStep) {
  for (double a : opacityGrid()) {
    for (int k : {1, 2, 3, 7, 10, 1000, 1000000}) {
      // Composite k samples of opacity f = f_{1/k}(a): the total opacity 1 - (1 - f)^k must be a,
      // and the premultiplied colours of eq. (27) sum to one step's, since
      // sum_i c_eff f (1 - f)^i = c_eff (1 - (1 - f)^k).
      const double f = alphaCorrect(a, 1.0 / k);
      const double total = -std::expm1(k * std::log1p(-f));
      // 1e-300 absorbs f_{1/k}(a) = a/k underflowing for denormal a.
      EXPECT_NEAR(total, a, 1e-13 * a + 1e-300) << "a=" << a << " k=" << k;
      if (a <= 0.5) {
        // ln T too, where 1 - f is well conditioned (near a = 1 callers use the t or ln t forms).
        EXPECT_NEAR(k * std::log1p(-f), std::log1p(-a), 1e-13 * -std::log1p(-a) + 1e-300)
            << "a=" << a << " k=" << k;
      }
    }
  }
}

TEST(AlphaCorrection, RatesCompose) {
  // eq. (20-21): rescaling by m, then by n, is rescaling by m n.
  for (double a : {1e-9, 0.1, 0.5, 0.9, 1.0 - 1e-7}) {
    for (double m : {1e-3, 0.5, 3.0}) {
      for (double n : {1e-2, 2.0, 7.0}) {
        const double rhs = alphaCorrect(a, m * n);
        // In ln t, where the intermediate transparency t^m keeps all its digits:
        EXPECT_NEAR(alphaCorrectFromLogT(m * std::log1p(-a), n), rhs, 1e-13 * rhs);
        // Through opacities only where 1 - f_m(a) is not a rounded sliver of 1.
        const double fm = alphaCorrect(a, m);
        if (fm <= 0.999) {
          EXPECT_NEAR(alphaCorrect(fm, n), rhs, 1e-12 * rhs) << a << " " << m << " " << n;
        }
      }
    }
  }
}

TEST(AlphaCorrection, ZeroRateIsNoOp) {
  for (double a : opacityGrid()) {
    EXPECT_EQ(alphaCorrect(a, 0.0), 0.0) << a;
    EXPECT_EQ(gm(a, 0.0), 0.0) << a;
    EXPECT_EQ(alphaCorrectFromT(a, 0.0), 0.0) << a;
    EXPECT_EQ(gmFromT(a, 0.0), 0.0) << a;
    EXPECT_EQ(alphaCorrectFromLogT(-a, 0.0), 0.0) << a;
    EXPECT_EQ(gmFromLogT(-a, 0.0), 0.0) << a;
    EXPECT_EQ(alphaCorrect(float(a), 0.0f), 0.0f) << a;
    EXPECT_EQ(gm(float(a), 0.0f), 0.0f) << a;
  }
}

TEST(AlphaCorrection, OpaqueStaysOpaque) {
  for (double m : rateGrid()) {
    EXPECT_EQ(alphaCorrect(1.0, m), 1.0) << m;
    EXPECT_EQ(gm(1.0, m), 1.0) << m;
    EXPECT_EQ(alphaCorrectFromT(0.0, m), 1.0) << m;
    EXPECT_EQ(gmFromT(0.0, m), 1.0) << m;
    EXPECT_EQ(alphaCorrectFromLogT(-kInf, m), 1.0) << m;
    EXPECT_EQ(gmFromLogT(-kInf, m), 1.0) << m;
    EXPECT_EQ(alphaCorrect(1.0f, float(m)), 1.0f) << m;
    EXPECT_EQ(gm(1.0f, float(m)), 1.0f) << m;
  }
}

TEST(AlphaCorrection, NeverNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double inputs[] = {nan, -1.0, -0.0, 0.0, 1e-320, 0.5, 1.0, 2.0, inf, -inf};
  const double rates[] = {nan, -1.0, 0.0, 1e-300, 1.0, 1e300, inf};
  for (double x : inputs) {
    for (double m : rates) {
      EXPECT_FALSE(std::isnan(alphaCorrect(x, m))) << x << " " << m;
      EXPECT_FALSE(std::isnan(gm(x, m))) << x << " " << m;
      EXPECT_FALSE(std::isnan(alphaCorrectFromT(x, m))) << x << " " << m;
      EXPECT_FALSE(std::isnan(gmFromT(x, m))) << x << " " << m;
      EXPECT_FALSE(std::isnan(alphaCorrectFromLogT(-x, m))) << x << " " << m;
      EXPECT_FALSE(std::isnan(gmFromLogT(-x, m))) << x << " " << m;
    }
  }
  EXPECT_EQ(alphaCorrect(nan, 2.0), 0.0);  // NaN opacity is transparent, as extinctionFromOpacity
}

}  // namespace
}  // namespace mfrt::core
