// Whole-frame checks with analytic answers: a homogeneous slab clipped by a mesh plane
// gives T = (1 - a)^(L / unit) at every step (alpha correction, eq. 21) and the march
// stops exactly at the plane; the default scene renders.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/support/test_scenes.h"

namespace mfrt::scenes {
namespace {

/// The shared slab (tests/support/test_scenes.h) with a green quad `distance` ahead of the
/// camera; `extra` adds integrator keys.
std::string slabScene(double stepVoxels, double alpha, double distance, const std::string& extra = "") {
  const std::string quad = R"(, "meshes": [{"procedural": {"type": "quad", "size": 1.0},
                "transform": {"translate": [0, 0, )" + std::to_string(distance - 0.5) + R"(]},
                "color": [0, 1, 0]}])";
  return testing::slabScene(alpha, stepVoxels, extra, quad);
}

TEST(Render, HomogeneousSlabTransparencyDoesNotDependOnStep) {
  const double alpha = 0.05, distance = 1.0, voxel = 0.05;
  const double a = double(float(alpha));  // the table stores float
  const double expected = std::pow(1.0 - a, distance / voxel);
  for (double step : {1.0, 0.5, 0.25, 1.0 / 7.0}) {
    const Scene scene = parseScene(slabScene(step, alpha, distance), "slab.json");
    const Renderer renderer(scene);
    const RenderResult r = renderer.render(RenderOptions{1, 16, {}, 0.0});
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const Vec4 c = r.film.rgba(x, y);
        // Volume in front: C.r = 1 - T_vol; the opaque quad behind adds T_vol * green.
        EXPECT_NEAR(c.r, 1.0 - expected, 1e-5) << "step " << step;
        EXPECT_NEAR(c.g, expected, 1e-5) << "step " << step;  // headlight cosine is 1
        EXPECT_EQ(r.film.transparency(x, y), 0.0f);  // the quad is opaque
      }
  }
}

TEST(Render, MarchStopsExactlyAtThePlane) {
  // Distances that are not multiples of the step: the last span ends at t_hit itself.
  for (double distance : {0.3, 0.7777, 1.2345}) {
    const Scene scene = parseScene(slabScene(1.0, 0.2, distance), "slab.json");
    const Renderer renderer(scene);
    const RenderResult r = renderer.render(RenderOptions{1, 16, {}, 0.0});
    const double expected = std::pow(1.0 - double(0.2f), distance / 0.05);
    EXPECT_NEAR(r.film.rgba(1, 1).g, expected, 1e-6) << distance;
    // Reference integrator (eq. 18) agrees.
    const Renderer::PixelReference ref = renderer.referencePixel(1, 1);
    EXPECT_NEAR(ref.transparency, expected, 1e-6);  // the quad sits at a float position
    EXPECT_TRUE(ref.converged);
  }
}

TEST(Render, DefaultSceneRendersSomethingInFrontAndBehindTheTorus) {
  Scene copy = loadScene(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  copy.camera = copy.camera.withResolution(64, 48);
  const RenderResult r = Renderer(copy).render(RenderOptions{2, 16, {}, 0.0});
  int opaque = 0, partial = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const float t = r.film.transparency(x, y);
      EXPECT_TRUE(std::isfinite(t) && t >= 0.0f && t <= 1.0f);
      opaque += t == 0.0f;
      partial += t > 0.0f && t < 0.99f;
    }
  EXPECT_GT(opaque, 50);   // torus pixels
  EXPECT_GT(partial, 200);  // volume pixels
  EXPECT_GT(r.stats.samples, 0u);
  EXPECT_GT(r.stats.surfaceHits, 0u);
}

}  // namespace
}  // namespace mfrt::scenes
