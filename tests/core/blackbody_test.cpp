// core::blackbodyRgb and BlackbodyTable against a reference computed here independently:
// Planck's law (the SI constants written out again), normalised by its value at the peak
// found by golden-section search (not Wien's constant), integrated against the tabulated
// CIE 1931 2-degree colour matching functions at their own 5 nm knots (trapezoid, no
// interpolation), to linear sRGB. The two integrations differ in rule and step only, so they
// agree to 2e-3 of the largest channel. The table of numbers is cross-checked by the analytic
// CIE fit of Wyman, Sloan and Shirley (JCGT 2013), within 3 percent of the largest channel
// for T >= 1500 K (its red tail is about 20 percent low beyond 680 nm, which dominates
// colder spectra).
#include "core/blackbody.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace {

using mfrt::DVec3;

/// Wavelength (nm), x-bar, y-bar, z-bar: CIE 1931 2-degree, 5 nm.
constexpr double kCie[81][4] = {
    {380, 0.001368, 0.000039, 0.006450},
    {385, 0.002236, 0.000064, 0.010550},
    {390, 0.004243, 0.000120, 0.020050},
    {395, 0.007650, 0.000217, 0.036210},
    {400, 0.014310, 0.000396, 0.067850},
    {405, 0.023190, 0.000640, 0.110200},
    {410, 0.043510, 0.001210, 0.207400},
    {415, 0.077630, 0.002180, 0.371300},
    {420, 0.134380, 0.004000, 0.645600},
    {425, 0.214770, 0.007300, 1.039050},
    {430, 0.283900, 0.011600, 1.385600},
    {435, 0.328500, 0.016840, 1.622960},
    {440, 0.348280, 0.023000, 1.747060},
    {445, 0.348060, 0.029800, 1.782600},
    {450, 0.336200, 0.038000, 1.772110},
    {455, 0.318700, 0.048000, 1.744100},
    {460, 0.290800, 0.060000, 1.669200},
    {465, 0.251100, 0.073900, 1.528100},
    {470, 0.195360, 0.090980, 1.287640},
    {475, 0.142100, 0.112600, 1.041900},
    {480, 0.095640, 0.139020, 0.812950},
    {485, 0.057950, 0.169300, 0.616200},
    {490, 0.032010, 0.208020, 0.465180},
    {495, 0.014700, 0.258600, 0.353300},
    {500, 0.004900, 0.323000, 0.272000},
    {505, 0.002400, 0.407300, 0.212300},
    {510, 0.009300, 0.503000, 0.158200},
    {515, 0.029100, 0.608200, 0.111700},
    {520, 0.063270, 0.710000, 0.078250},
    {525, 0.109600, 0.793200, 0.057250},
    {530, 0.165500, 0.862000, 0.042160},
    {535, 0.225750, 0.914850, 0.029840},
    {540, 0.290400, 0.954000, 0.020300},
    {545, 0.359700, 0.980300, 0.013400},
    {550, 0.433450, 0.994950, 0.008750},
    {555, 0.512050, 1.000000, 0.005750},
    {560, 0.594500, 0.995000, 0.003900},
    {565, 0.678400, 0.978600, 0.002750},
    {570, 0.762100, 0.952000, 0.002100},
    {575, 0.842500, 0.915400, 0.001800},
    {580, 0.916300, 0.870000, 0.001650},
    {585, 0.978600, 0.816300, 0.001400},
    {590, 1.026300, 0.757000, 0.001100},
    {595, 1.056700, 0.694900, 0.001000},
    {600, 1.062200, 0.631000, 0.000800},
    {605, 1.045600, 0.566800, 0.000600},
    {610, 1.002600, 0.503000, 0.000340},
    {615, 0.938400, 0.441200, 0.000240},
    {620, 0.854450, 0.381000, 0.000190},
    {625, 0.751400, 0.321000, 0.000100},
    {630, 0.642400, 0.265000, 0.000050},
    {635, 0.541900, 0.217000, 0.000030},
    {640, 0.447900, 0.175000, 0.000020},
    {645, 0.360800, 0.138200, 0.000010},
    {650, 0.283500, 0.107000, 0.000000},
    {655, 0.218700, 0.081600, 0.000000},
    {660, 0.164900, 0.061000, 0.000000},
    {665, 0.121200, 0.044580, 0.000000},
    {670, 0.087400, 0.032000, 0.000000},
    {675, 0.063600, 0.023200, 0.000000},
    {680, 0.046770, 0.017000, 0.000000},
    {685, 0.032900, 0.011920, 0.000000},
    {690, 0.022700, 0.008210, 0.000000},
    {695, 0.015840, 0.005723, 0.000000},
    {700, 0.011359, 0.004102, 0.000000},
    {705, 0.008111, 0.002929, 0.000000},
    {710, 0.005790, 0.002091, 0.000000},
    {715, 0.004109, 0.001484, 0.000000},
    {720, 0.002899, 0.001047, 0.000000},
    {725, 0.002049, 0.000740, 0.000000},
    {730, 0.001440, 0.000520, 0.000000},
    {735, 0.001000, 0.000361, 0.000000},
    {740, 0.000690, 0.000249, 0.000000},
    {745, 0.000476, 0.000172, 0.000000},
    {750, 0.000332, 0.000120, 0.000000},
    {755, 0.000235, 0.000085, 0.000000},
    {760, 0.000166, 0.000060, 0.000000},
    {765, 0.000117, 0.000042, 0.000000},
    {770, 0.000083, 0.000030, 0.000000},
    {775, 0.000059, 0.000021, 0.000000},
    {780, 0.000042, 0.000015, 0.000000},
};

double planck(double nm, double kelvin) {
  const double h = 6.62607015e-34, c = 2.99792458e8, k = 1.380649e-23, l = nm * 1e-9;
  return 2.0 * h * c * c / (l * l * l * l * l * (std::exp(h * c / (l * k * kelvin)) - 1.0));
}

/// Peak spectral radiance by golden-section search over wavelength (nm).
double peakRadiance(double kelvin) {
  double a = 10.0, b = 1e7;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int i = 0; i < 200; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (planck(c, kelvin) > planck(d, kelvin)) b = d;
    else a = c;
  }
  return planck(0.5 * (a + b), kelvin);
}

DVec3 toLinearSrgb(const DVec3& xyz) {
  // IEC 61966-2-1 (sRGB) XYZ -> linear RGB, D65.
  return DVec3(3.2404542 * xyz.x - 1.5371385 * xyz.y - 0.4985314 * xyz.z,
               -0.9692660 * xyz.x + 1.8760108 * xyz.y + 0.0415560 * xyz.z,
               0.0556434 * xyz.x - 0.2040259 * xyz.y + 1.0572252 * xyz.z);
}

DVec3 referenceRgb(double kelvin) {
  const double peak = peakRadiance(kelvin);
  DVec3 xyz(0.0);
  double yIntegral = 0.0;
  for (int i = 0; i < 81; ++i) {
    const double w = (i == 0 || i == 80) ? 2.5 : 5.0;
    const double s = planck(kCie[i][0], kelvin) / peak;
    xyz += w * s * DVec3(kCie[i][1], kCie[i][2], kCie[i][3]);
    yIntegral += w * kCie[i][2];
  }
  return toLinearSrgb(xyz / yIntegral);
}

double lobe(double x, double mu, double s1, double s2) {
  const double t = (x - mu) / (x < mu ? s1 : s2);
  return std::exp(-0.5 * t * t);
}

/// The analytic multi-lobe fit of the CIE 1931 functions, integrated at 1 nm, 360-830 nm.
DVec3 fitRgb(double kelvin) {
  const double peak = peakRadiance(kelvin);
  DVec3 xyz(0.0);
  double yIntegral = 0.0;
  for (int nm = 360; nm <= 830; ++nm) {
    const double l = nm;
    const DVec3 cmf(1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) -
                        0.065 * lobe(l, 501.1, 20.4, 26.2),
                    0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1),
                    1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8));
    xyz += planck(l, kelvin) / peak * cmf;
    yIntegral += cmf.y;
  }
  return toLinearSrgb(xyz / yIntegral);
}

double largest(const DVec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

const double kTemperatures[] = {1000, 1500, 2000, 3000, 4000, 5000, 6500, 10000, 20000};

TEST(Blackbody, RgbMatchesPlanckIntegratedAgainstCie1931) {
  for (double t : kTemperatures) {
    const DVec3 got = mfrt::core::blackbodyRgb(t), want = referenceRgb(t);
    const double tol = 2e-3 * largest(want);
    EXPECT_NEAR(got.x, want.x, tol) << t << " K";
    EXPECT_NEAR(got.y, want.y, tol) << t << " K";
    EXPECT_NEAR(got.z, want.z, tol) << t << " K";
    std::printf("blackbody %6.0f K: mfrt (%.6g, %.6g, %.6g), reference (%.6g, %.6g, %.6g)\n", t, got.x, got.y,
                got.z, want.x, want.y, want.z);
  }
  // Figures (reference): 1000 K is a dim red, 6500 K nearly white, 10000 K blue-white.
  const DVec3 r1000 = referenceRgb(1000), r6500 = referenceRgb(6500), r10000 = referenceRgb(10000);
  EXPECT_GT(r1000.x, 100 * r1000.y);
  EXPECT_NEAR(r6500.x / r6500.z, 1.0, 0.05);
  EXPECT_NEAR(r6500.y / r6500.z, 0.95, 0.05);
  EXPECT_GT(r10000.z, r10000.x);
  EXPECT_EQ(mfrt::core::blackbodyRgb(0.0), DVec3(0.0));
  EXPECT_EQ(mfrt::core::blackbodyRgb(-5.0), DVec3(0.0));
  EXPECT_EQ(mfrt::core::blackbodyRgb(std::nan("")), DVec3(0.0));
}

TEST(Blackbody, CieTableAgreesWithTheAnalyticFit) {
  for (double t : kTemperatures) {
    if (t < 1500) continue;
    const DVec3 table = referenceRgb(t), fit = fitRgb(t);
    const double tol = 0.03 * largest(table);
    EXPECT_NEAR(table.x, fit.x, tol) << t << " K";
    EXPECT_NEAR(table.y, fit.y, tol) << t << " K";
    EXPECT_NEAR(table.z, fit.z, tol) << t << " K";
  }
}

TEST(Blackbody, TableInterpolatesWithinItsStatedError) {
  const mfrt::core::BlackbodyTable table(12000.0, 2.5);
  const double top = 2.5 * largest(mfrt::core::blackbodyRgb(4000.0));  // near the largest channel anywhere
  for (double t = 700.0; t < 12000.0; t += 137.3) {
    const DVec3 want = 2.5 * mfrt::core::blackbodyRgb(t);
    const mfrt::Vec3 got = table(t);
    const double tol = 1e-5 * top;
    EXPECT_NEAR(got.x, want.x, tol) << t;
    EXPECT_NEAR(got.y, want.y, tol) << t;
    EXPECT_NEAR(got.z, want.z, tol) << t;
  }
  EXPECT_EQ(table(0.0), mfrt::Vec3(0.0f));
  EXPECT_EQ(table(-1.0), mfrt::Vec3(0.0f));
  const DVec3 hottest = 2.5 * mfrt::core::blackbodyRgb(12000.0);
  EXPECT_NEAR(table(50000.0).z, hottest.z, 1e-6 * hottest.z);  // beyond the table: its last entry
}

}  // namespace
