// Smooth normals on anisotropic voxels (issue 18, item 3): a lit sphere, its signed distance
// sampled on 0.032 x 0.032 x 0.015 voxels (the CT head's 3.2 x 3.2 x 1.5 mm, in metres/100),
// shaded by one directional light with diffuse-only NWM (eq. 15: c' = (n.l) c), against the
// analytic sphere. The analytic gradient of the trilinear interpolant jumps at every cell face
// (stripes); central differences one voxel apart -- the trilinear interpolation of the voxels'
// central differences, continuous across faces -- shade within the stated tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "scenes/mfrt.h"
#include "volume/openvdb_interop.h"

namespace mfrt {
namespace {

constexpr double kRadius = 0.5;

struct ShadingError {
  double max = 0.0, rms = 0.0;
  int pixels = 0;
  std::vector<Vec4> image;  ///< the film's premultiplied RGBA
};

/// Renders the sphere with `method` and compares each opaque pixel's straight colour C / A
/// with max(0, n.l) at the point the pixel's opacity-weighted depth AOV puts the surface
/// (n = that point's radial direction: the signed distance's exact gradient).
ShadingError sphereShadingError(volume::GradientMethod method, const openvdb::Vec3d& voxel = {0.032, 0.032, 0.015}) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(-0.1f);
  auto transform = openvdb::math::Transform::createLinearTransform(1.0);
  transform->postScale(voxel);
  grid->setTransform(transform);
  auto acc = grid->getAccessor();
  const int nx = int(std::ceil(0.64 / voxel.x())), ny = int(std::ceil(0.64 / voxel.y())),
            nz = int(std::ceil(0.64 / voxel.z()));  // covers |x| < 0.64
  for (int i = -nx; i <= nx; ++i)
    for (int j = -ny; j <= ny; ++j)
      for (int k = -nz; k <= nz; ++k) {
        const DVec3 p(voxel.x() * i, voxel.y() * j, voxel.z() * k);
        const double v = kRadius - glm::length(p);  // signed distance, > 0 inside
        if (v > -0.1) acc.setValue(openvdb::Coord(i, j, k), float(v));
      }

  Scene scene;
  core::Camera::Desc cam;
  cam.position = DVec3(0.0, 1.6, 2.5);  // oblique to the thin z slices
  cam.lookAt = DVec3(0.0);
  cam.verticalFovDegrees = 30.0;
  cam.width = cam.height = 64;
  scene.camera = core::Camera(cam);
  TransferFunction tf;
  tf.lo = -0.1;
  tf.hi = 0.1;
  tf.color = {{-0.1, Vec3(1.0f)}, {0.1, Vec3(1.0f)}};
  // Opaque within 0.004 (a quarter of the thinnest voxel) inside the zero crossing.
  tf.opacity = {{-0.1, 0.0f}, {0.0, 0.0f}, {0.004, 0.98f}, {0.1, 0.98f}};
  tf.bitWidth = 12;
  scene.volume = makeVolume(volume::volumeFromGrids({{"distance", grid}}), tf);
  volume::NwmSettings nwm;
  nwm.gradient = method;
  nwm.kEmissive = 0.0;
  nwm.kDiffuse = 1.0;
  nwm.kSpecular = 0.0;
  scene.volume->lighting = nwm;
  core::Light light;
  light.direction = glm::normalize(DVec3(-0.3, -0.8, -0.6));
  scene.lights.push_back(light);
  scene.integrator.stepVoxels = 0.25;
  scene.output.aovs.depth = true;

  const RenderResult r = SceneRenderer(scene).render(RenderOptions{2, 16, {}, 0.0});
  ShadingError e;
  double sum = 0.0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Vec4 c = r.film.rgba(x, y);
      if (!(c.a > 0.999f)) continue;  // silhouettes: partly covered pixels
      const core::Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
      const DVec3 p = ray.origin + double(r.film.depth(x, y)) * ray.direction;
      const double expected = std::max(0.0, glm::dot(glm::normalize(p), -light.direction));
      if (expected < 0.05) continue;  // the terminator, where max(0, .) kinks
      const double error = std::abs(double(c.r) / double(c.a) - expected);
      e.max = std::max(e.max, error);
      sum += error * error;
      ++e.pixels;
    }
  e.rms = std::sqrt(sum / std::max(e.pixels, 1));
  e.image = r.film.rgbaBuffer();
  return e;
}

TEST(SmoothNormals, LitSphereOnAnisotropicVoxelsShadesCloseToTheAnalyticSphere) {
  const ShadingError analytic = sphereShadingError(volume::GradientMethod::Analytic);
  const ShadingError smooth = sphereShadingError(volume::GradientMethod::CentralDifference);
  std::printf("sphere shading error |C/A - max(0, n.l)| over %d pixels: analytic trilinear max %.4f rms %.4f, "
              "central differences max %.4f rms %.4f\n",
              smooth.pixels, analytic.max, analytic.rms, smooth.max, smooth.rms);
  ASSERT_GT(smooth.pixels, 500);
  EXPECT_LT(smooth.max, analytic.max);
  EXPECT_LT(smooth.rms, analytic.rms);
  // The stated tolerance of the smooth normals: max 0.01, RMS 0.003 of a unit Lambert term
  // (measured 0.0040 and 0.0011; the analytic gradient 0.031 and 0.0080).
  EXPECT_LT(smooth.max, 0.01);
  EXPECT_LT(smooth.rms, 0.003);
  // "auto", the default, is central differences on these voxels: the same image.
  EXPECT_EQ(sphereShadingError(volume::GradientMethod::Auto).image, smooth.image);
}

TEST(SmoothNormals, AutoIsAnalyticOnCubicVoxelsAndSmoothOnAnisotropicOnes) {
  using volume::GradientMethod;
  EXPECT_EQ(volume::resolveGradientMethod(GradientMethod::Auto, 0.5, 0.5, 0.5), GradientMethod::Analytic);
  EXPECT_EQ(volume::resolveGradientMethod(GradientMethod::Auto, 3.2, 3.2, 1.5), GradientMethod::CentralDifference);
  EXPECT_EQ(volume::resolveGradientMethod(GradientMethod::Auto, 1.0, 1.0, 1.02), GradientMethod::CentralDifference);
  EXPECT_EQ(volume::resolveGradientMethod(GradientMethod::Analytic, 3.2, 3.2, 1.5), GradientMethod::Analytic);
  // On cubic voxels "auto" keeps the analytic gradient: the images of existing scenes stay.
  const openvdb::Vec3d cubic(0.024, 0.024, 0.024);
  const ShadingError analytic = sphereShadingError(GradientMethod::Analytic, cubic);
  const ShadingError smooth = sphereShadingError(GradientMethod::CentralDifference, cubic);
  std::printf("cubic 0.024 voxels, %d pixels: analytic trilinear max %.4f rms %.4f, central differences max %.4f rms %.4f\n",
              smooth.pixels, analytic.max, analytic.rms, smooth.max, smooth.rms);
  EXPECT_EQ(sphereShadingError(GradientMethod::Auto, cubic).image, analytic.image);
}

}  // namespace
}  // namespace mfrt
