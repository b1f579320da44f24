// The scene's image-plane filter through the renderer: the trivial filter is the plain
// centre ray bit for bit, explicit and tensor filters give finite images in range, the tensor
// filter is counted and falls back on surfaces, and bad `filter` objects are load errors.
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/image_metrics.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"

namespace mfrt::scenes {
namespace {

const std::string kDefault = std::string(MFRT_SOURCE_DIR) + "/scenes/default.json";

/// default.json at 24x18, orthographic, with or without its torus.
nlohmann::json smallOrtho(bool meshes) {
  nlohmann::json j = readSceneJson(kDefault);
  j["camera"].erase("fovY");
  j["camera"]["projection"] = "orthographic";
  j["camera"]["frameWidth"] = 2.6;
  j["camera"]["resolution"] = nlohmann::json::array({24, 18});
  if (!meshes) j.erase("meshes");
  return j;
}

RenderResult renderJson(const nlohmann::json& j) {
  const Scene scene = parseScene(j.dump(), kDefault);
  return Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
}

void expectInRange(const core::Film& f) {
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x) {
      const Vec4 c = f.rgba(x, y);
      for (int k = 0; k < 4; ++k) {
        ASSERT_TRUE(std::isfinite(c[k]));
        ASSERT_GE(c[k], 0.0f);
      }
      ASSERT_GE(f.transparency(x, y), 0.0f);
      ASSERT_LE(f.transparency(x, y), 1.0f);
    }
}

TEST(PixelFiltering, OneBoxSampleIsThePlainRay) {
  nlohmann::json j = smallOrtho(true);
  const RenderResult plain = renderJson(j);
  j["filter"] = {{"type", "box"}, {"samples", 1}};
  const RenderResult box = renderJson(j);
  const core::ImageError e = core::compareFilms(box.film, plain.film);
  EXPECT_EQ(e.maxRgba, 0.0);
  EXPECT_EQ(e.maxT, 0.0);
}

TEST(PixelFiltering, ExplicitFiltersTraceNxNRays) {
  nlohmann::json j = smallOrtho(true);
  for (const char* type : {"box", "tent", "gaussian"}) {
    j["filter"] = {{"type", type}, {"samples", 3}};
    const RenderResult r = renderJson(j);
    EXPECT_EQ(r.stats.rays, 9u * 24u * 18u) << type;
    expectInRange(r.film);
  }
}

TEST(PixelFiltering, TensorFilterIsCloserToSupersamplingThanOneRay) {
  nlohmann::json j = smallOrtho(false);
  j["filter"] = {{"type", "gaussian"}, {"samples", 12}, {"sigma", 0.5}};
  const RenderResult ref = renderJson(j);
  j["filter"] = {{"type", "tensor"}, {"samples", 4}, {"sigma", 0.5}};
  const RenderResult tensor = renderJson(j);
  j.erase("filter");
  const RenderResult one = renderJson(j);
  expectInRange(tensor.film);
  EXPECT_EQ(tensor.stats.tensorPixels, 24u * 18u);
  const double eTensor = core::compareFilms(tensor.film, ref.film).rmseRgba;
  const double eOne = core::compareFilms(one.film, ref.film).rmseRgba;
  std::printf("RMSE vs explicit 12x12 Gaussian: one ray %.3e, tensor %.3e, fallbacks %llu\n", eOne,
              eTensor, (unsigned long long)tensor.stats.tensorFallbacks);
  EXPECT_LT(eTensor, eOne);
}

TEST(PixelFiltering, TensorFallsBackOnSurfaces) {
  nlohmann::json j = smallOrtho(true);
  j["filter"] = {{"type", "tensor"}, {"samples", 2}};
  const RenderResult r = renderJson(j);
  EXPECT_GT(r.stats.tensorFallbacks, 0u);  // the torus
  EXPECT_LT(r.stats.tensorFallbacks, r.stats.tensorPixels);
  expectInRange(r.film);
}

TEST(PixelFiltering, BadFilterObjectsAreLoadErrors) {
  nlohmann::json j = smallOrtho(false);
  j["filter"] = {{"type", "lanczos"}};
  EXPECT_THROW(parseScene(j.dump(), kDefault), Error);
  j["filter"] = {{"type", "box"}, {"samples", 0}};
  EXPECT_THROW(parseScene(j.dump(), kDefault), Error);
  j["filter"] = {{"type", "box"}, {"sampels", 2}};
  EXPECT_THROW(parseScene(j.dump(), kDefault), Error);
  nlohmann::json p = readSceneJson(kDefault);
  p["filter"] = {{"type", "tensor"}};
  EXPECT_THROW(parseScene(p.dump(), kDefault), Error);  // perspective
}

}  // namespace
}  // namespace mfrt::scenes
