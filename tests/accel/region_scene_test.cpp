// Embree ray setup: the intervals RegionScene returns are ordered, disjoint and equal
// the union of brute-force slab tests against every box (random boxes, random rays).
#include <gtest/gtest.h>

#include <random>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "core/ray_box.h"

namespace mfrt::accel {
namespace {

std::vector<core::Interval> bruteForce(const core::Ray& ray, const std::vector<Box3>& boxes,
                                       double tMax) {
  std::vector<core::Interval> all;
  for (const Box3& b : boxes) {
    const core::Interval iv = core::intersectBox(ray, b, 0.0, tMax);
    if (!iv.empty()) all.push_back(iv);
  }
  std::sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.tNear < b.tNear; });
  std::vector<core::Interval> merged;
  for (const core::Interval& iv : all) {
    if (!merged.empty() && iv.tNear <= merged.back().tFar)
      merged.back().tFar = std::max(merged.back().tFar, iv.tFar);
    else
      merged.push_back(iv);
  }
  return merged;
}

TEST(RegionScene, SingleBoxGivesSlabInterval) {
  Device device;
  RegionScene scene(device, {Box3{DVec3(-1.0), DVec3(1.0)}});
  std::vector<core::Interval> out;
  scene.intervals(core::Ray{DVec3(0.0, 0.0, -5.0), DVec3(0.0, 0.0, 1.0)}, 0.0, 1e30, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].tNear, 4.0);
  EXPECT_DOUBLE_EQ(out[0].tFar, 6.0);
  // Clipped by a surface at t = 5.
  scene.intervals(core::Ray{DVec3(0.0, 0.0, -5.0), DVec3(0.0, 0.0, 1.0)}, 0.0, 5.0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].tFar, 5.0);
  // Origin inside the box: starts at 0.
  scene.intervals(core::Ray{DVec3(0.0), DVec3(1.0, 0.0, 0.0)}, 0.0, 1e30, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].tNear, 0.0);
  EXPECT_DOUBLE_EQ(out[0].tFar, 1.0);
}

TEST(RegionScene, MatchesBruteForceOnRandomBoxesAndRays) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> pos(-10.0, 10.0), size(0.1, 3.0), dir(-1.0, 1.0);
  std::vector<Box3> boxes;
  for (int i = 0; i < 200; ++i) {
    const DVec3 lo(pos(rng), pos(rng), pos(rng));
    boxes.push_back({lo, lo + DVec3(size(rng), size(rng), size(rng))});
  }
  Device device;
  RegionScene scene(device, boxes);
  std::vector<core::Interval> out;
  int nonEmpty = 0;
  for (int r = 0; r < 2000; ++r) {
    DVec3 d(dir(rng), dir(rng), dir(rng));
    if (r % 10 == 0) {
      d = DVec3(0.0, 0.0, r % 20 == 0 ? 1.0 : -1.0);  // axis-parallel rays too
    }
    const core::Ray ray{DVec3(pos(rng), pos(rng), pos(rng)) * 1.5, glm::normalize(d)};
    const double tMax = r % 3 == 0 ? 8.0 : 1e30;
    scene.intervals(ray, 0.0, tMax, out);
    const std::vector<core::Interval> expected = bruteForce(ray, boxes, tMax);
    ASSERT_EQ(out.size(), expected.size()) << "ray " << r;
    for (std::size_t i = 0; i < out.size(); ++i) {
      EXPECT_DOUBLE_EQ(out[i].tNear, expected[i].tNear);
      EXPECT_DOUBLE_EQ(out[i].tFar, expected[i].tFar);
      if (i) {
        EXPECT_LT(out[i - 1].tFar, out[i].tNear);  // ordered and disjoint
      }
    }
    nonEmpty += !out.empty();
  }
  EXPECT_GT(nonEmpty, 200);  // the test exercised real overlaps
}

}  // namespace
}  // namespace mfrt::accel
