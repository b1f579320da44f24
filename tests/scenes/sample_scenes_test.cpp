// The sample scenes of section 2 (scenes/*.json): each loads and renders a small frame
// (resolution patched to 32x24) whose colours are the ones its decoder is meant to give.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

namespace mfrt::scenes {
namespace {

constexpr int kW = 32, kH = 24;

core::Film renderSample(const std::string& name) {
  const std::string path = std::string(MFRT_SOURCE_DIR) + "/scenes/" + name + ".json";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, true, /*ignore_comments=*/true);
  j["camera"]["resolution"] = {kW, kH};
  const Scene scene = parseScene(j.dump(), path);
  const Renderer renderer(scene);
  return renderer.render(RenderOptions{2, 8, {}}).film;
}

/// Mean rgba over the pixel box [x0, x1) x [y0, y1).
Vec4 mean(const core::Film& f, int x0, int y0, int x1, int y1) {
  Vec4 s(0.0f);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) s += f.rgba(x, y);
  return s / float((x1 - x0) * (y1 - y0));
}

TEST(SampleScenes, RgbaVolumeRedGrowsRightGreenGrowsUp) {
  const core::Film f = renderSample("rgba_volume");
  const Vec4 left = mean(f, 0, 0, kW / 2, kH), right = mean(f, kW / 2, 0, kW, kH);
  const Vec4 top = mean(f, 0, 0, kW, kH / 2), bottom = mean(f, 0, kH / 2, kW, kH);
  EXPECT_GT(right.r, 1.5f * left.r);
  EXPECT_GT(top.g, 1.5f * bottom.g);
  EXPECT_GT(mean(f, 0, 0, kW, kH).a, 0.1f);
}

TEST(SampleScenes, SegmentationMakesCategoryOneOpaqueRed) {
  const core::Film f = renderSample("segmentation");
  const Vec4 sphere = mean(f, 12, 10, 14, 12);  // label-1 sphere, left of centre
  EXPECT_GT(sphere.r, 3.0f * sphere.g);
  EXPECT_GT(sphere.r, 3.0f * sphere.b);
  EXPECT_NEAR(sphere.a, 1.0f, 1e-3f);
  const Vec4 cloud = mean(f, 20, 15, 22, 17);  // intensity only: pale blue
  EXPECT_GT(cloud.b, cloud.r);
  EXPECT_GT(cloud.a, 0.3f);
}

TEST(SampleScenes, LuminanceAlphaIsWarm) {
  const core::Film f = renderSample("luminance_alpha");
  const Vec4 m = mean(f, 0, 0, kW, kH);
  EXPECT_GT(m.a, 0.1f);
  EXPECT_GT(m.r, m.g);
  EXPECT_GT(m.g, m.b);
}

TEST(SampleScenes, TwoScansMaxColourInTheOverlap) {
  const core::Film f = renderSample("two_scans");
  const Vec4 left = mean(f, 9, 11, 11, 13), right = mean(f, 21, 11, 23, 13), mid = mean(f, 15, 11, 17, 13);
  EXPECT_GT(left.r, 2.0f * left.b);
  EXPECT_GT(right.b, 2.0f * right.r);
  EXPECT_GT(mid.r, 2.0f * mid.g);  // magenta: max of red and blue
  EXPECT_GT(mid.b, 2.0f * mid.g);
  EXPECT_GT(mid.a, left.a);  // complement-multiply opacity of both scans
}

TEST(SampleScenes, ShadowFieldDarkensTheRight) {
  const core::Film f = renderSample("shadow_field");
  const Vec4 lit = mean(f, 10, 11, 12, 13), shadowed = mean(f, 20, 11, 22, 13);
  EXPECT_GT(lit.a, 0.5f);
  EXPECT_NEAR(shadowed.a, lit.a, 0.2f);  // the shadow multiplies colour, keeps opacity
  EXPECT_GT(lit.r, 2.0f * shadowed.r);
}

TEST(SampleScenes, DepthFogWashesOutDistantMaterial) {
  const core::Film f = renderSample("depth_fog");
  const Vec4 nearBlob = mean(f, 9, 15, 11, 17), farBlob = mean(f, 19, 8, 21, 10);
  ASSERT_GT(nearBlob.a, 0.3f);
  ASSERT_GT(farBlob.a, 0.3f);
  EXPECT_GT(farBlob.g / farBlob.r, 2.0f * nearBlob.g / nearBlob.r);
}

}  // namespace
}  // namespace mfrt::scenes
