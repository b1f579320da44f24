// Closest-hit queries on embedded meshes: exact distances to planes, misses, clipping range.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cstdlib>
#include <string>

#include "accel/device.h"
#include "accel/surface_scene.h"
#include "core/errors.h"
#include "scenes/mesh_loader.h"
#include "tests/accel/embree_precision.h"

namespace mfrt::accel {
namespace {

TEST(SurfaceScene, QuadAtKnownDistanceIsHitThere) {
  core::TriangleMesh quad = scenes::makeQuad(4.0);
  core::transformMesh(quad, glm::translate(Mat4(1.0f), Vec3(0.0f, 0.0f, 2.5f)));
  Device device;
  SurfaceScene scene(device, {&quad});
  const SurfaceHit hit = scene.intersect(core::Ray{DVec3(0.3, -0.2, 0.0), DVec3(0.0, 0.0, 1.0)},
                                         0.0, 1e30);
  ASSERT_TRUE(hit.hit());
  // Embree's float arithmetic is entitled to a few ulps (tests/accel/embree_precision.h); a
  // hit on the wrong plane or a miss is still caught.
  EXPECT_NEAR(hit.t, 2.5, testutil::embreeDistanceTolerance(2.5));
  EXPECT_EQ(hit.meshId, 0u);
  EXPECT_FALSE(scene.intersect(core::Ray{DVec3(3.0, 0.0, 0.0), DVec3(0.0, 0.0, 1.0)}, 0.0, 1e30).hit());
  EXPECT_FALSE(scene.intersect(core::Ray{DVec3(0.0), DVec3(0.0, 0.0, 1.0)}, 0.0, 2.0).hit());
}

TEST(SurfaceScene, ClosedSphereStopsRaysFromOutside) {
  const core::TriangleMesh sphere = scenes::makeSphere(1.0, 24);
  Device device;
  SurfaceScene scene(device, {&sphere});
  for (int i = 0; i < 64; ++i) {
    const double a = 0.1 * i;
    const DVec3 origin(5.0 * std::cos(a), 0.3 * std::sin(3.0 * a), 5.0 * std::sin(a));
    const DVec3 target(0.2 * std::sin(a), 0.1, 0.0);
    const SurfaceHit hit = scene.intersect(core::Ray{origin, glm::normalize(target - origin)}, 0.0, 1e30);
    ASSERT_TRUE(hit.hit()) << i;
    EXPECT_GT(hit.t, 3.9);
    EXPECT_LT(hit.t, 4.5);
  }
}

TEST(Device, UnknownIsaCapIsAnErrorNamingTheChoices) {
  const char* previous = std::getenv("MFRT_EMBREE_ISA");
  const std::string saved = previous ? previous : "";
  ::setenv("MFRT_EMBREE_ISA", "avx3000", 1);
  try {
    Device device;
    ADD_FAILURE() << "an unknown ISA cap was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("MFRT_EMBREE_ISA=avx3000: expected one of sse4.2, avx, avx2, avx512"),
              std::string::npos) << e.what();
  }
  if (previous) ::setenv("MFRT_EMBREE_ISA", saved.c_str(), 1);
  else ::unsetenv("MFRT_EMBREE_ISA");
}

}  // namespace
}  // namespace mfrt::accel
