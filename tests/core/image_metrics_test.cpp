// Film comparison: exact RMSE and maximum on hand-made films.
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/image_metrics.h"

namespace mfrt::core {
namespace {

TEST(ImageMetrics, RmseAndMaxOfKnownDifference) {
  Film a(2, 1), b(2, 1);
  a.setPixel(0, 0, Vec3(0.5f, 0.0f, 0.0f), 0.5f, 0.5f);
  b.setPixel(0, 0, Vec3(0.5f, 0.0f, 0.0f), 0.5f, 0.5f);
  a.setPixel(1, 0, Vec3(0.2f, 0.0f, 0.0f), 0.0f, 1.0f);
  b.setPixel(1, 0, Vec3(0.0f), 0.0f, 0.5f);
  const ImageError e = compareFilms(a, b);
  EXPECT_NEAR(e.rmseRgba, std::sqrt(0.04 / 8.0), 1e-7);
  EXPECT_NEAR(e.maxRgba, 0.2, 1e-7);
  EXPECT_NEAR(e.rmseT, std::sqrt(0.25 / 2.0), 1e-7);
  EXPECT_NEAR(e.maxT, 0.5, 1e-7);
  EXPECT_TRUE(std::isinf(compareFilms(a, a).psnr));
  EXPECT_THROW(compareFilms(a, Film(1, 1)), Error);
}

}  // namespace
}  // namespace mfrt::core
