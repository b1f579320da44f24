// Pixel filters: deterministic stratified positions, normalised weights, supports that cross
// the pixel border.
#include "core/pixel_filter.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mfrt::core {
namespace {

double weightSum(const std::vector<FilterSample>& s) {
  double sum = 0.0;
  for (const FilterSample& f : s) sum += f.weight;
  return sum;
}

TEST(PixelFilter, OneSampleIsTheCentreRay) {
  for (FilterKind k : {FilterKind::Box, FilterKind::Tent, FilterKind::Gaussian}) {
    const auto s = filterSamples({k, 1, 0.5, 0.0});
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].dx, 0.0);
    EXPECT_EQ(s[0].dy, 0.0);
    EXPECT_EQ(s[0].weight, 1.0);
  }
}

TEST(PixelFilter, BoxIsUniformOverThePixel) {
  const auto s = filterSamples({FilterKind::Box, 4, 0.5, 0.0});
  ASSERT_EQ(s.size(), 16u);
  for (const FilterSample& f : s) {
    EXPECT_DOUBLE_EQ(f.weight, 1.0 / 16.0);
    EXPECT_LT(std::abs(f.dx), 0.5);
    EXPECT_LT(std::abs(f.dy), 0.5);
  }
  EXPECT_DOUBLE_EQ(s[0].dx, -0.375);
  EXPECT_DOUBLE_EQ(s[15].dy, 0.375);
}

TEST(PixelFilter, WeightsNormalisedAndSymmetric) {
  for (FilterKind k : {FilterKind::Box, FilterKind::Tent, FilterKind::Gaussian})
    for (int n : {2, 3, 4, 7, 16}) {
      const auto s = filterSamples({k, n, 0.6, 0.0});
      EXPECT_NEAR(weightSum(s), 1.0, 1e-14);
      double mx = 0.0, my = 0.0;
      for (const FilterSample& f : s) {
        mx += f.weight * f.dx;
        my += f.weight * f.dy;
        EXPECT_GT(f.weight, 0.0);
      }
      EXPECT_NEAR(mx, 0.0, 1e-14);  // first moment zero: linear images are reproduced
      EXPECT_NEAR(my, 0.0, 1e-14);
    }
}

TEST(PixelFilter, SupportCrossesThePixelBorder) {
  const auto tent = filterSamples({FilterKind::Tent, 4, 0.5, 0.0});
  EXPECT_DOUBLE_EQ(tent.front().dx, -0.75);  // stratum centres of [-1, 1]
  const auto gauss = filterSamples({FilterKind::Gaussian, 4, 0.5, 0.0});
  EXPECT_DOUBLE_EQ(filterRadius({FilterKind::Gaussian, 4, 0.5, 0.0}), 1.5);
  EXPECT_DOUBLE_EQ(gauss.front().dx, -1.125);
  EXPECT_EQ(filterKernel({FilterKind::Tent, 4, 0.5, 0.0}, 1.01, 0.0), 0.0);
}

TEST(PixelFilter, GaussianSecondMomentApproachesSigmaSquared) {
  const double sigma = 0.7;
  const auto s = filterSamples({FilterKind::Gaussian, 64, sigma, 0.0});
  double m2 = 0.0;
  for (const FilterSample& f : s) m2 += f.weight * f.dx * f.dx;
  // Truncation at 3 sigma removes 2.7% of the mass, mostly at large |dx|.
  EXPECT_NEAR(m2 / (sigma * sigma), 0.973, 0.01);
}

TEST(PixelFilter, Deterministic) {
  const auto a = filterSamples({FilterKind::Gaussian, 5, 0.4, 0.0});
  const auto b = filterSamples({FilterKind::Gaussian, 5, 0.4, 0.0});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].dx, b[i].dx);
    EXPECT_EQ(a[i].weight, b[i].weight);
  }
}

}  // namespace
}  // namespace mfrt::core
