// Camera rays: unit directions, the centre ray along the view, the frame's extent.
#include <gtest/gtest.h>

#include "core/camera.h"
#include "core/errors.h"

namespace mfrt::core {
namespace {

TEST(Camera, PerspectiveCentreRayLooksAtTarget) {
  Camera::Desc d;
  d.position = DVec3(0.0, 0.0, 5.0);
  d.lookAt = DVec3(0.0);
  d.width = 64;
  d.height = 32;
  d.verticalFovDegrees = 90.0;
  const Camera cam(d);
  const Ray centre = cam.generateRay(32.0, 16.0);
  EXPECT_NEAR(centre.direction.z, -1.0, 1e-15);
  EXPECT_NEAR(glm::length(cam.generateRay(3.0, 7.0).direction), 1.0, 1e-15);
  // Top edge of a 90 degree frustum: 45 degrees up.
  const Ray top = cam.generateRay(32.0, 0.0);
  EXPECT_NEAR(top.direction.y, -top.direction.z, 1e-12);
}

TEST(Camera, OrthographicRaysAreParallelAndSpanTheFrame) {
  Camera::Desc d;
  d.projection = Projection::Orthographic;
  d.position = DVec3(0.0, 0.0, 5.0);
  d.frameWidth = 4.0;
  d.width = 40;
  d.height = 20;
  const Camera cam(d);
  const Ray left = cam.generateRay(0.0, 10.0), right = cam.generateRay(40.0, 10.0);
  EXPECT_EQ(left.direction, right.direction);
  EXPECT_NEAR(right.origin.x - left.origin.x, 4.0, 1e-12);
  EXPECT_NEAR(cam.generateRay(20.0, 0.0).origin.y, 1.0, 1e-12);
}

TEST(Camera, RejectsDegenerateFrames) {
  Camera::Desc d;
  d.lookAt = d.position;
  EXPECT_THROW(Camera{d}, SceneError);
  Camera::Desc up;
  up.position = DVec3(0.0, 5.0, 0.0);
  up.up = DVec3(0.0, 1.0, 0.0);
  EXPECT_THROW(Camera{up}, SceneError);
  Camera::Desc res;
  res.width = 0;
  EXPECT_THROW(Camera{res}, SceneError);
}

}  // namespace
}  // namespace mfrt::core
