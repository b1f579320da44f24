// The tensor filter, eq. (29), and its colour counterpart against explicit Gaussian
// supersampling of analytic fields: many parallel rays, each integrated by the test itself
// with the same discrete compositing as the filter's central ray.
#include "core/tensor_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>

namespace mfrt::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Analytic optics on rays along +z through transverse (x, y); samples at segment midpoints.
struct Field {
  std::function<double(double, double, double)> kappa;  // extinction per unit length
  std::function<DVec3(double, double, double)> color;   // effective colour
  double depth = 2.0;
  int segments = 64;
  double length() const { return depth / segments; }
  double z(int k) const { return (k + 0.5) * length(); }
  OpticalSample at(double x, double y, double z) const {
    OpticalSample s;
    s.extinction = kappa(x, y, z);
    s.color = Vec3(color(x, y, z));
    return s;
  }
};

FrontToBack explicitRay(const Field& f, double x, double y) {
  FrontToBack acc;
  for (int k = 0; k < f.segments; ++k) acc.composite(f.at(x, y, f.z(k)), f.length());
  return acc;
}

TensorCompositor tensorRay(const Field& f, double sigma, double h) {
  TensorCompositor tc(sigma);
  OpticalSample stencil[kStencilSize];
  for (int k = 0; k < f.segments; ++k) {
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) stencil[stencilIndex(i, j)] = f.at(i * h, j * h, f.z(k));
    tc.composite(stencil, f.length(), h);
  }
  return tc;
}

struct Average {
  double transparency = 0.0;
  DVec3 color{0.0};
};

/// Gaussian average over parallel rays on a (2n+1)^2 grid spanning +-8 sigma; the trapezoid
/// rule on a Gaussian-weighted smooth integrand converges spectrally.
Average explicitGaussian(const Field& f, double sigma, int n = 24) {
  Average a;
  double wsum = 0.0;
  const double dx = 8.0 * sigma / n;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double x = i * dx, y = j * dx;
      const double w = std::exp(-(x * x + y * y) / (2.0 * sigma * sigma));
      const FrontToBack r = explicitRay(f, x, y);
      a.transparency += w * r.transparency();
      a.color += w * r.color();
      wsum += w;
    }
  a.transparency /= wsum;
  a.color /= wsum;
  return a;
}

TEST(TensorFilter, TransverselyUniformGivesExactlyTheRay) {
  Field f;
  // Piecewise-constant in z: no a + b z the compiler may contract into an FMA at one call
  // site and not at another, so both sides see bit-identical samples.
  f.kappa = [](double, double, double z) { return z < 0.7 ? 0.5 : (z < 1.3 ? 2.0 : 0.25); };
  f.color = [](double, double, double z) { return DVec3(z < 1.0 ? 0.25 : 0.75, 0.5, 0.125); };
  const FrontToBack ray = explicitRay(f, 0.0, 0.0);
  for (double sigma : {0.0, 1e-3, 0.1, 10.0}) {
    const TensorCompositor tc = tensorRay(f, sigma, 0.05);
    const TensorTransparency tt = tc.neighbourhoodTransparency();
    EXPECT_EQ(tt.fallback, TensorFallback::None);
    EXPECT_EQ(tt.transparency, ray.transparency());
    EXPECT_EQ(tc.neighbourhoodColor(), ray.color());
    EXPECT_EQ(tc.ray().transparency(), ray.transparency());
  }
}

TEST(TensorFilter, LinearLogTGivesTheAnalyticGaussian) {
  // ln T(r + w) = ln T(r) + g.w exactly, so T(N) = T(r) exp(sigma^2 |g|^2 / 2).
  const double sigma = 0.3;
  const DVec2 g(0.8, -1.3);
  const TensorTransparency tt = tensorTransparency(std::exp(-3.0), -3.0, g, Sym2{}, sigma);
  EXPECT_EQ(tt.fallback, TensorFallback::None);
  EXPECT_NEAR(tt.transparency, std::exp(-3.0 + 0.5 * sigma * sigma * glm::dot(g, g)), 1e-16);
  // Through the compositor with a linear extinction field and the test's own rays.
  Field f;
  f.kappa = [](double x, double y, double z) { return 1.5 + 0.4 * x - 0.25 * y + 0.1 * z; };
  f.color = [](double, double, double) { return DVec3(1.0); };
  const TensorCompositor tc = tensorRay(f, sigma, 0.1);
  const double gx = -0.4 * f.depth, gy = 0.25 * f.depth;
  const double expected =
      tc.ray().transparency() * std::exp(0.5 * sigma * sigma * (gx * gx + gy * gy));
  EXPECT_NEAR(tc.neighbourhoodTransparency().transparency / expected, 1.0, 1e-12);
  EXPECT_NEAR(tc.neighbourhoodTransparency().transparency,
              explicitGaussian(f, sigma).transparency, 1e-10);
}

TEST(TensorFilter, QuadraticLogTIsExact) {
  // ln t quadratic transversely: eq. (29) is exact; the colour counterpart is exact for
  // quadratic emission too (checked against the test's explicit rays).
  Field f;
  f.kappa = [](double x, double y, double z) {
    return 0.8 + 0.3 * x - 0.2 * y + 0.5 * x * x + 0.3 * x * y + 0.9 * y * y + 0.05 * z;
  };
  f.color = [](double, double, double) { return DVec3(0.6, 0.3, 0.1); };
  for (double sigma : {0.05, 0.2}) {
    const TensorCompositor tc = tensorRay(f, sigma, 0.1);
    const Average ref = explicitGaussian(f, sigma, 32);
    EXPECT_NEAR(tc.neighbourhoodTransparency().transparency, ref.transparency, 1e-10) << sigma;
  }
}

TEST(TensorFilter, ColourCounterpartExactForQuadraticJets) {
  // int p(w) E(w) exp(g.w + w^T M w / 2) d^2w = F E_q[E] with F the eq. (29) factor.
  const double sigma = 0.4;
  const DVec2 g(0.5, -0.7);
  const Sym2 M{-1.2, 0.4, -0.6};
  ColorJet e;
  e.value = DVec3(0.3, 0.5, 0.7);
  e.du = DVec3(0.2, -0.1, 0.0);
  e.dv = DVec3(-0.3, 0.1, 0.4);
  e.duu = DVec3(0.5, -0.2, 0.1);
  e.duv = DVec3(0.1, 0.3, -0.2);
  e.dvv = DVec3(-0.4, 0.2, 0.3);
  const TensorTransparency tt = tensorTransparency(1.0, 0.0, g, M, sigma);
  ASSERT_EQ(tt.fallback, TensorFallback::None);
  const DVec3 analytic = tt.transparency * tiltedExpectation(e, tt);
  DVec3 numeric(0.0);
  double F = 0.0, wsum = 0.0;
  const int n = 60;
  const double d = 8.0 * sigma / n;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double u = i * d, v = j * d;
      const double p = std::exp(-(u * u + v * v) / (2 * sigma * sigma));
      const double x = g.x * u + g.y * v + 0.5 * (M.xx * u * u + 2 * M.xy * u * v + M.yy * v * v);
      const DVec3 E = e.value + e.du * u + e.dv * v +
                      0.5 * (e.duu * u * u + 2.0 * e.duv * u * v + e.dvv * v * v);
      numeric += p * std::exp(x) * E;
      F += p * std::exp(x);
      wsum += p;
    }
  EXPECT_NEAR(F / wsum, tt.transparency, 1e-12);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(numeric[c] / wsum, analytic[c], 1e-12);
}

TEST(TensorFilter, SmoothRandomFieldsConvergeToSupersampling) {
  std::mt19937 rng(20240607u);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  struct Wave { double kx, ky, kz, phase, amp; };
  std::vector<Wave> kw, cw;
  for (int i = 0; i < 4; ++i) kw.push_back({2 * U(rng), 2 * U(rng), 3 * U(rng), 3 * U(rng), 0.2 * U(rng)});
  for (int i = 0; i < 3; ++i) cw.push_back({2 * U(rng), 2 * U(rng), 3 * U(rng), 3 * U(rng), 0.3 * U(rng)});
  Field f;
  f.kappa = [kw](double x, double y, double z) {
    double s = 1.0;
    for (const Wave& w : kw) s += w.amp * std::sin(w.kx * x + w.ky * y + w.kz * z + w.phase);
    return 1.2 * s;
  };
  f.color = [cw](double x, double y, double z) {
    DVec3 c(0.5, 0.4, 0.6);
    for (int i = 0; i < 3; ++i) {
      const Wave& w = cw[i];
      c[i] += w.amp * std::sin(w.kx * x + w.ky * y + w.kz * z + w.phase);
    }
    return c;
  };
  double prevT = 0.0, prevC = 0.0;
  const double sigmas[] = {0.2, 0.1, 0.05, 0.025};
  for (int s = 0; s < 4; ++s) {
    const double sigma = sigmas[s];
    const TensorCompositor tc = tensorRay(f, sigma, sigma);  // stencil spacing h = sigma
    const Average ref = explicitGaussian(f, sigma);
    const double errT = std::abs(tc.neighbourhoodTransparency().transparency - ref.transparency);
    const double errC = glm::length(tc.neighbourhoodColor() - ref.color);
    const double rayT = std::abs(tc.ray().transparency() - ref.transparency);
    const double rayC = glm::length(tc.ray().color() - ref.color);
    EXPECT_EQ(tc.fallback(), TensorFallback::None);
    if (sigma <= 0.1) {  // once sigma is below the field's length scale (k sigma < 0.2)
      EXPECT_LT(errT, 0.05 * rayT) << sigma;  // far better than the single ray
      EXPECT_LT(errC, 0.05 * rayC) << sigma;
    }
    if (s > 0) {
      const double orderT = std::log2(prevT / errT), orderC = std::log2(prevC / errC);
      std::printf("sigma %.3f: |dT| %.3e (ray %.3e), |dC| %.3e (ray %.3e), order T %.2f C %.2f\n",
                  sigma, errT, rayT, errC, rayC, orderT, orderC);
      EXPECT_GT(orderT, 3.5);  // observed ~4: the neglected terms are O(w^4) and O(w^3) g.w
      EXPECT_GT(orderC, 3.5);
    }
    prevT = errT;
    prevC = errC;
  }
}

TEST(TensorFilter, SigmaZeroAndTinySigma) {
  const DVec2 g(3.0, -2.0);
  const Sym2 M{-5.0, 1.0, -2.0};
  const double T = 0.123456789, logT = std::log(T);
  const TensorTransparency zero = tensorTransparency(T, logT, g, M, 0.0);
  EXPECT_EQ(zero.transparency, T);
  EXPECT_EQ(zero.fallback, TensorFallback::None);
  const TensorTransparency tiny = tensorTransparency(T, logT, g, M, 1e-20);
  EXPECT_EQ(tiny.fallback, TensorFallback::None);
  EXPECT_EQ(tiny.transparency, T);  // correction ~1e-40 is below T's resolution
  const TensorTransparency small = tensorTransparency(T, logT, g, M, 1e-6);
  EXPECT_EQ(small.fallback, TensorFallback::None);
  // ln correction = sigma^2 (|g|^2 - tr M) / 2 + O(sigma^4), kept to full precision by log1p.
  EXPECT_NEAR(small.logCorrection / (0.5e-12 * (13.0 - 7.0)), 1.0, 1e-9);
  // A compositor with sigma = 0 is the plain ray, bit for bit.
  Field f;
  f.kappa = [](double x, double y, double z) { return 1.0 + std::sin(x + 2 * y + z); };
  f.color = [](double x, double, double) { return DVec3(0.5 + 0.5 * std::cos(x)); };
  const TensorCompositor tc = tensorRay(f, 0.0, 0.1);
  EXPECT_EQ(tc.neighbourhoodTransparency().transparency, explicitRay(f, 0, 0).transparency());
}

TEST(TensorFilter, ZeroTensorsGiveTheRay) {
  const TensorTransparency tt = tensorTransparency(0.5, std::log(0.5), DVec2(0.0), Sym2{}, 0.7);
  EXPECT_EQ(tt.transparency, 0.5);
  EXPECT_EQ(tt.fallback, TensorFallback::None);
  // M = 0 alone: pure gradient term.
  const TensorTransparency g = tensorTransparency(0.5, std::log(0.5), DVec2(1.0, 0.0), Sym2{}, 0.5);
  EXPECT_NEAR(g.transparency, 0.5 * std::exp(0.125), 1e-15);
}

TEST(TensorFilter, FallbackWhereTheGaussianIntegralDiverges) {
  // I - sigma^2 M loses positive definiteness once an eigenvalue of M reaches 1 / sigma^2.
  const double sigma = 0.5;
  EXPECT_EQ(tensorTransparency(0.5, std::log(0.5), DVec2(0.0), Sym2{4.0, 0.0, 0.0}, sigma).fallback,
            TensorFallback::NotPositiveDefinite);
  EXPECT_EQ(tensorTransparency(0.5, std::log(0.5), DVec2(0.0), Sym2{3.0, 0.0, 0.0}, sigma).fallback,
            TensorFallback::None);
  // Indefinite through the off-diagonal: diagonal fine, eigenvalue 1 + 5 > 4.
  EXPECT_EQ(tensorTransparency(0.5, std::log(0.5), DVec2(0.0), Sym2{1.0, 5.0, 1.0}, sigma).fallback,
            TensorFallback::NotPositiveDefinite);
  // Opaque ray and non-finite input.
  EXPECT_EQ(tensorTransparency(0.0, -kInf, DVec2(1.0), Sym2{}, sigma).fallback,
            TensorFallback::Opaque);
  EXPECT_EQ(tensorTransparency(0.5, -0.7, DVec2(NAN, 0.0), Sym2{}, sigma).fallback,
            TensorFallback::NonFinite);
  EXPECT_EQ(tensorTransparency(0.5, -0.7, DVec2(0.0), Sym2{}, kInf).fallback,
            TensorFallback::NonFinite);
  EXPECT_EQ(tensorTransparency(0.5, -0.7, DVec2(5.0), Sym2{}, 1.0, 1.0).fallback,
            TensorFallback::LargeCorrection);
  // A compositor that meets an opaque sample falls back and keeps the ray's own result.
  Field f;
  f.kappa = [](double x, double, double z) { return z > 1.0 && x > 0.0 ? kInf : 0.5; };
  f.color = [](double, double, double) { return DVec3(1.0); };
  const TensorCompositor tc = tensorRay(f, 0.2, 0.1);
  EXPECT_NE(tc.neighbourhoodTransparency().fallback, TensorFallback::None);
  EXPECT_EQ(tc.neighbourhoodTransparency().transparency, tc.ray().transparency());
  EXPECT_EQ(tc.neighbourhoodColor(), tc.ray().color());
}

TEST(TensorFilter, OutputFiniteAndInUnitRange) {
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int clamped = 0, fallbacks = 0;
  for (int i = 0; i < 20000; ++i) {
    const double logT = -50.0 * std::abs(U(rng)) * std::abs(U(rng));
    const double scale = std::pow(10.0, 3.0 * U(rng));
    const DVec2 g(scale * U(rng), scale * U(rng));
    const Sym2 M{scale * U(rng), scale * U(rng), scale * U(rng)};
    const double sigma = std::pow(10.0, 2.0 * U(rng) - 1.0);
    const TensorTransparency tt = tensorTransparency(std::exp(logT), logT, g, M, sigma);
    ASSERT_TRUE(std::isfinite(tt.transparency));
    ASSERT_GE(tt.transparency, 0.0);
    ASSERT_LE(tt.transparency, 1.0);
    clamped += tt.clamped;
    fallbacks += tt.fallback != TensorFallback::None;
  }
  EXPECT_GT(clamped, 0);
  EXPECT_GT(fallbacks, 0);
}

TEST(TensorFilter, JetsFromStencilExactForQuadratics) {
  const auto q = [](double u, double v) { return 1.0 + 2.0 * u - 3.0 * v + 0.5 * u * u - 0.7 * u * v + 0.2 * v * v; };
  const double h = 0.25;
  double f[kStencilSize];
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) f[stencilIndex(i, j)] = q(i * h, j * h);
  const ScalarJet jet = jetFromStencil(f, h);
  EXPECT_NEAR(jet.value, 1.0, 1e-14);
  EXPECT_NEAR(jet.gradient.x, 2.0, 1e-13);
  EXPECT_NEAR(jet.gradient.y, -3.0, 1e-13);
  EXPECT_NEAR(jet.hessian.xx, 1.0, 1e-12);
  EXPECT_NEAR(jet.hessian.xy, -0.7, 1e-12);
  EXPECT_NEAR(jet.hessian.yy, 0.4, 1e-12);
}

}  // namespace
}  // namespace mfrt::core
