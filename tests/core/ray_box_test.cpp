// Ray/box intervals against analytic boxes, including axis-parallel rays (+0 and -0
// direction components) and origins exactly on a face.
#include <gtest/gtest.h>

#include <cfenv>

#include "core/ray_box.h"

namespace mfrt::core {
namespace {

const Box3 kUnitBox{DVec3(0.0), DVec3(1.0)};
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(RayBox, DiagonalRayEntersAndLeavesAtAnalyticDistances) {
  const Ray ray{DVec3(-1.0, 0.5, 0.5), glm::normalize(DVec3(1.0, 0.0, 0.0))};
  const Interval iv = intersectBox(ray, kUnitBox, 0.0, kInf);
  EXPECT_DOUBLE_EQ(iv.tNear, 1.0);
  EXPECT_DOUBLE_EQ(iv.tFar, 2.0);
}

TEST(RayBox, ObliqueRayMatchesSlabFormula) {
  const DVec3 d = glm::normalize(DVec3(1.0, 1.0, 0.0));
  const Ray ray{DVec3(-0.5, -0.25, 0.5), d};
  const Interval iv = intersectBox(ray, kUnitBox, 0.0, kInf);
  // Enters through x = 0 at t = 0.5/dx, leaves through y = 1 at t = 1.25/dy.
  EXPECT_NEAR(iv.tNear, 0.5 / d.x, 1e-15);
  EXPECT_NEAR(iv.tFar, 1.25 / d.y, 1e-15);
}

TEST(RayBox, AxisParallelRaysWithSignedZeroComponents) {
  for (double zero : {0.0, -0.0}) {
    const Ray inside{DVec3(0.5, 0.5, -2.0), DVec3(zero, zero, 1.0)};
    const Interval iv = intersectBox(inside, kUnitBox, 0.0, kInf);
    EXPECT_DOUBLE_EQ(iv.tNear, 2.0);
    EXPECT_DOUBLE_EQ(iv.tFar, 3.0);
    const Ray outside{DVec3(1.5, 0.5, -2.0), DVec3(zero, zero, 1.0)};
    EXPECT_TRUE(intersectBox(outside, kUnitBox, 0.0, kInf).empty());
  }
}

TEST(RayBox, OriginOnFaceAndOnSlabPlane) {
  // Origin on the x = 0 face, going in: interval starts at 0.
  const Ray onFace{DVec3(0.0, 0.5, 0.5), DVec3(1.0, 0.0, 0.0)};
  Interval iv = intersectBox(onFace, kUnitBox, 0.0, kInf);
  EXPECT_DOUBLE_EQ(iv.tNear, 0.0);
  EXPECT_DOUBLE_EQ(iv.tFar, 1.0);
  // Ray lying in the y = 1 slab plane, parallel to it: the closed box still contains it.
  const Ray inPlane{DVec3(-1.0, 1.0, 0.5), DVec3(1.0, 0.0, 0.0)};
  iv = intersectBox(inPlane, kUnitBox, 0.0, kInf);
  EXPECT_DOUBLE_EQ(iv.tNear, 1.0);
  EXPECT_DOUBLE_EQ(iv.tFar, 2.0);
  // Origin on the far face, going out: a single point.
  const Ray leaving{DVec3(1.0, 0.5, 0.5), DVec3(1.0, 0.0, 0.0)};
  iv = intersectBox(leaving, kUnitBox, 0.0, kInf);
  EXPECT_FALSE(iv.empty());
  EXPECT_DOUBLE_EQ(iv.length(), 0.0);
}

TEST(RayBox, NoFloatingPointExceptionsOnParallelRays) {
  std::feclearexcept(FE_ALL_EXCEPT);
  const Ray ray{DVec3(0.0, 0.0, 0.0), DVec3(0.0, -0.0, 1.0)};
  (void)intersectBox(ray, kUnitBox, 0.0, kInf);
  EXPECT_FALSE(std::fetestexcept(FE_INVALID | FE_DIVBYZERO));
}

TEST(RayBox, MissAndClipRange) {
  const Ray ray{DVec3(-1.0, 2.0, 0.5), DVec3(1.0, 0.0, 0.0)};
  EXPECT_TRUE(intersectBox(ray, kUnitBox, 0.0, kInf).empty());
  const Ray through{DVec3(-1.0, 0.5, 0.5), DVec3(1.0, 0.0, 0.0)};
  const Interval clipped = intersectBox(through, kUnitBox, 0.0, 1.25);
  EXPECT_DOUBLE_EQ(clipped.tNear, 1.0);
  EXPECT_DOUBLE_EQ(clipped.tFar, 1.25);
  EXPECT_TRUE(intersectBox(through, kUnitBox, 0.0, 0.5).empty());
}

}  // namespace
}  // namespace mfrt::core
