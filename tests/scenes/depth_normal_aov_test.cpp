// The depth and normal AOVs through whole frames (scenes/depth_normal_aovs.cpp): a plane at a
// known distance, a slab of uniform medium between two clip planes (closed-form
// opacity-weighted depth), a blob's normal by symmetry; and they leave the image's bits alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/image_writer.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

namespace mfrt::scenes {
namespace {

RenderResult renderText(const std::string& text) {
  return Renderer(parseScene(text, "aov.json")).render(RenderOptions{1, 16, {}, 0.0});
}

/// The 4 x 4 quad in z = 0 facing +z, seen from z = 3 (perspective, 40 degrees).
std::string planeScene(const std::string& aovs) {
  return R"({
    "camera": {"position": [0, 0, 3], "lookAt": [0, 0, 0], "resolution": [16, 12]},
    "meshes": [{"procedural": {"type": "quad", "size": 4}, "color": [0.8, 0.8, 0.8]}],
    "filter": {"samples": 1},
    "output": {"aovs": )" + aovs + R"(}
  })";
}

TEST(DepthNormalAov, PlaneAtKnownDistance) {
  const Scene scene = parseScene(planeScene(R"(["depth", "normal"])"), "plane.json");
  const RenderResult r = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 16; ++x) {
      // The centre ray meets z = 0 at t = 3 / cos(angle to the axis).
      const core::Ray ray = scene.camera.generateRay(x + 0.5, y + 0.5);
      const double expected = 3.0 / -ray.direction.z;
      // Embree intersects in float: a few ulps of t (tests/accel/embree_precision.h).
      EXPECT_NEAR(r.film.depth(x, y), expected, 4e-6 * expected) << x << "," << y;
      EXPECT_EQ(r.film.normal(x, y), Vec3(0, 0, 1)) << x << "," << y;
    }
  EXPECT_EQ(r.stats.aovSamples, 0u);  // no volume: nothing classified
}

TEST(DepthNormalAov, CostNothingAndLeaveTheImageWhenNotAsked) {
  const RenderResult with = renderText(planeScene(R"(["depth", "normal"])"));
  const RenderResult without = renderText(planeScene("[]"));
  EXPECT_EQ(with.film.rgbaBuffer(), without.film.rgbaBuffer());
  EXPECT_EQ(with.film.transparencyBuffer(), without.film.transparencyBuffer());
  EXPECT_EQ(without.film.depth(3, 3), 0.0f);  // no buffer
  EXPECT_EQ(with.stats.surfaceQueries, without.stats.surfaceQueries);  // the pass is not counted as the image's
}

/// A uniform box of medium cut to the slab 0.5 >= z >= -0.5 by two clip planes, seen along -z
/// by an orthographic camera from z = 5: every ray crosses [4.5, 5.5] of uniform extinction.
std::string slabScene(const std::string& aovs, double step) {
  return R"({
    "camera": {"projection": "orthographic", "position": [0, 0, 5], "lookAt": [0, 0, 0],
               "frameWidth": 2, "resolution": [6, 6]},
    "volume": {"procedural": {"type": "box", "voxelSize": 0.1, "lower": [-3, -3, -3], "upper": [3, 3, 3]},
               "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1], [1, 1, 1, 1]],
                                    "opacity": [[0, 0.05], [1, 0.05]]}},
    "clip": [{"point": [0, 0, 0.5], "normal": [0, 0, -1]}, {"point": [0, 0, -0.5], "normal": [0, 0, 1]}],
    "integrator": {"step": )" + std::to_string(step) + R"(, "terminationTransparency": 0},
    "filter": {"samples": 1},
    "output": {"aovs": )" + aovs + R"(}
  })";
}

TEST(DepthNormalAov, UniformSlabHasTheClosedFormOpacityWeightedDepth) {
  for (double step : {0.5, 0.13, 0.05}) {
    const RenderResult r = renderText(slabScene(R"(["depth"])", step));
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) {
        // kappa from the image's own T = e^{-kappa L}, L = 1; then
        // depth = t0 + 1/kappa - L T / (1 - T) (core/depth_normal_accumulator_test.cpp).
        const double t = r.film.transparency(x, y);
        ASSERT_GT(t, 0.05);
        ASSERT_LT(t, 0.95);
        const double kappa = -std::log(t);
        const double expected = 4.5 + 1.0 / kappa - t / (1.0 - t);
        // T is float in the film: its rounding (6e-8) moves kappa by 6e-8 / T; the depth's
        // sensitivity to kappa is below 1/kappa^2.
        EXPECT_NEAR(r.film.depth(x, y), expected, 1e-5) << step << ": " << x << "," << y;
      }
    EXPECT_GT(r.stats.aovSamples, 0u);
  }
}

TEST(DepthNormalAov, BlobNormalFacesTheViewerAndTiltsOutwards) {
  const std::string text = R"({
    "camera": {"projection": "orthographic", "position": [0, 0, 4], "lookAt": [0, 0, 0],
               "frameWidth": 4, "resolution": [9, 9]},
    "volume": {"procedural": {"type": "blobs", "voxelSize": 0.04, "blobs": [{"center": [0, 0, 0], "radius": 0.5}]},
               "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1], [1, 1, 1, 1]],
                                    "opacity": [[0, 0], [1, 0.3]]}},
    "filter": {"samples": 1},
    "output": {"aovs": ["depth", "normal"]}
  })";
  const RenderResult r = renderText(text);
  const Vec3 centre = r.film.normal(4, 4);
  EXPECT_GT(centre.z, 0.999f);  // by symmetry along +z, up to the voxel grid
  // Right of centre (x = 0.44) the blob's surface turns to +x, above it to +y (image y grows down).
  EXPECT_GT(r.film.normal(5, 4).x, 0.3f);
  EXPECT_GT(r.film.normal(4, 3).y, 0.3f);
  EXPECT_NEAR(glm::length(r.film.normal(5, 4)), 1.0f, 1e-6f);
  // The centre ray sees the blob from its front: depth before the centre plane z = 0 (t = 4).
  EXPECT_LT(r.film.depth(4, 4), 4.0f);
  EXPECT_GT(r.film.depth(4, 4), 3.5f);
  // A corner ray (r = 2.5, value e^-25 below the blob's cutoff) misses it: infinite depth, no normal.
  EXPECT_TRUE(std::isinf(r.film.depth(0, 0)));
  EXPECT_EQ(r.film.normal(0, 0), Vec3(0.0f));
}

TEST(DepthNormalAov, ExrCarriesNamedDepthAndNormalChannels) {
  const RenderResult r = renderText(planeScene(R"(["samples", "depth", "normal"])"));
  const std::string path = (std::filesystem::temp_directory_path() / "mfrt-depth-normal.exr").string();
  core::writeImage(r.film, path, Vec3(0.0f), {});
  const core::ImageData image = core::readImage(path);
  std::filesystem::remove(path);
  // OpenEXR stores channels sorted by name; find each by its name.
  const auto channel = [&](const std::string& name) {
    const auto it = std::find(image.channels.begin(), image.channels.end(), name);
    EXPECT_NE(it, image.channels.end()) << name;
    return std::size_t(it - image.channels.begin());
  };
  ASSERT_EQ(image.channels.size(), 10u);  // R G B A T samples depth normal.X normal.Y normal.Z
  const std::size_t nc = image.channels.size(), i = (5 * 16 + 7) * nc;
  EXPECT_EQ(image.pixels[i + channel("depth")], r.film.depth(7, 5));
  EXPECT_EQ(image.pixels[i + channel("samples")], r.film.samples(7, 5));
  EXPECT_EQ(image.pixels[i + channel("normal.X")], 0.0f);
  EXPECT_EQ(image.pixels[i + channel("normal.Y")], 0.0f);
  EXPECT_EQ(image.pixels[i + channel("normal.Z")], 1.0f);
}

}  // namespace
}  // namespace mfrt::scenes
