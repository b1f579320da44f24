// Effects on demand: a scene pays only for the effects it uses, and the render statistics
// show it. No surfaces -> no Embree surface query; no adaptivity -> no subdivision; no
// volume -> no ray-setup query or sample. The effects analysis names what a scene uses, the
// kernel compiled for it is reported, and the every-effect kernel (the counterfactual that
// measures an unused effect) gives the same image bit for bit.
#include <gtest/gtest.h>

#include <algorithm>

#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"

namespace mfrt::scenes {
namespace {

nlohmann::json smallDefault() {
  nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  applySetting(j, "camera.resolution", nlohmann::json::array({32, 24}));
  j["filter"] = {{"samples", 1}};  // one ray per pixel, explicitly (the file default refines edges)
  return j;
}

core::RenderStats statsOf(const nlohmann::json& j) {
  return Renderer(parseScene(j.dump(), std::string(MFRT_SOURCE_DIR) + "/scenes/default.json"))
      .render(RenderOptions{1, 16, {}, 0.0})
      .stats;
}

TEST(Effects, SceneWithoutSurfacesMakesNoSurfaceQuery) {
  nlohmann::json j = smallDefault();
  const core::RenderStats with = statsOf(j);
  EXPECT_EQ(with.surfaceQueries, with.rays);
  j.erase("meshes");
  const core::RenderStats without = statsOf(j);
  EXPECT_EQ(without.surfaceQueries, 0u);
  EXPECT_EQ(without.surfaceHits, 0u);
  EXPECT_GT(without.samples, 0u);
}

TEST(Effects, FixedStepMakesNoSubdivision) {
  nlohmann::json j = smallDefault();
  EXPECT_EQ(statsOf(j).subdivisions, 0u);
  applySetting(j, "integrator.step", 4.0);
  applySetting(j, "integrator.maxSubdivisionDepth", 3);
  applySetting(j, "integrator.transparencyThreshold", 0.001);
  EXPECT_GT(statsOf(j).subdivisions, 0u);
}

TEST(Effects, SceneWithoutVolumeTakesNoSample) {
  nlohmann::json j = smallDefault();
  j.erase("volume");
  const core::RenderStats s = statsOf(j);
  EXPECT_EQ(s.samples, 0u);
  EXPECT_EQ(s.intervalQueries, 0u);
  EXPECT_GT(s.surfaceHits, 0u);
}

RenderResult renderJson(const nlohmann::json& j) {
  const Scene scene = parseScene(j.dump(), std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  return Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
}

bool uses(const nlohmann::json& j, const std::string& effect) {
  const Scene scene = parseScene(j.dump(), std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  const std::vector<std::string> names = effectsOf(scene).names();
  return std::find(names.begin(), names.end(), effect) != names.end();
}

/// The default scene lit (NWM), with a shadowing directional light and adaptive steps.
nlohmann::json everyVolumeEffect() {
  nlohmann::json j = smallDefault();
  applySetting(j, "volume.lighting", nlohmann::json::parse(R"({"diffuse": 0.8, "specular": 0.3})"));
  j["lights"] = nlohmann::json::parse(R"([{"type": "directional", "direction": [-1, -1, -1]}])");
  j["shadows"] = nlohmann::json::parse(R"({"method": "rays"})");
  applySetting(j, "integrator.maxSubdivisionDepth", 3);
  applySetting(j, "integrator.transparencyThreshold", 0.01);
  return j;
}

TEST(Effects, AnalysisNamesWhatTheSceneUses) {
  nlohmann::json j = smallDefault();
  EXPECT_TRUE(uses(j, "volume"));
  EXPECT_TRUE(uses(j, "surfaces"));
  for (const char* unused : {"lighting", "gradients", "shadowRays", "shadowField", "adaptive",
                             "clipPlanes", "tensorFilter", "explicitSupersampling"})
    EXPECT_FALSE(uses(j, unused)) << unused;
  // A scene file without `filter` is anti-aliased by the neighbour rule (explicit rays at edges).
  nlohmann::json unfiltered = j;
  unfiltered.erase("filter");
  EXPECT_TRUE(uses(unfiltered, "explicitSupersampling"));
  const nlohmann::json all = everyVolumeEffect();
  for (const char* used : {"lighting", "gradients", "shadowRays", "adaptive"})
    EXPECT_TRUE(uses(all, used)) << used;
  nlohmann::json field = all;
  field["shadows"] = nlohmann::json::parse(R"({"method": "field"})");
  EXPECT_TRUE(uses(field, "shadowField"));
  field.erase("meshes");  // nothing left for a shadow ray: the field shadows the volume
  EXPECT_FALSE(uses(field, "shadowRays"));
}

TEST(Effects, KernelIsCompiledForTheSceneEffects) {
  // The default scene's single field takes the packet kernel (SIMD, float), unless disabled.
  EXPECT_EQ(renderJson(smallDefault()).kernel.rfind("unlit+fixed+packet(", 0), 0u);
  nlohmann::json scalar = smallDefault();
  applySetting(scalar, "integrator.simd", false);
  EXPECT_EQ(renderJson(scalar).kernel, "unlit+fixed");
  EXPECT_EQ(renderJson(everyVolumeEffect()).kernel, "lit+shadowed+adaptive");
  nlohmann::json j = smallDefault();
  applySetting(j, "integrator.kernel", "all-effects");
  EXPECT_EQ(renderJson(j).kernel, "all-effects(unlit+fixed)");
  j.erase("volume");
  EXPECT_EQ(renderJson(j).kernel, "");
}

TEST(Effects, EveryEffectKernelGivesTheSpecialisedImage) {
  for (nlohmann::json base : {smallDefault(), everyVolumeEffect()}) {
    applySetting(base, "integrator.simd", false);  // the specialised scalar kernel: same bits
    nlohmann::json generic = base;
    applySetting(generic, "integrator.kernel", "all-effects");
    const RenderResult a = renderJson(base), b = renderJson(generic);
    SCOPED_TRACE(a.kernel);
    EXPECT_EQ(a.stats.samples, b.stats.samples);
    EXPECT_EQ(a.stats.subdivisions, b.stats.subdivisions);
    EXPECT_EQ(a.stats.gradientEvaluations, b.stats.gradientEvaluations);
    EXPECT_EQ(a.stats.shadowRays, b.stats.shadowRays);
    for (int y = 0; y < a.film.height(); ++y)
      for (int x = 0; x < a.film.width(); ++x) {
        ASSERT_EQ(a.film.rgba(x, y), b.film.rgba(x, y)) << x << ", " << y;
        ASSERT_EQ(a.film.transparency(x, y), b.film.transparency(x, y)) << x << ", " << y;
      }
  }
}

}  // namespace
}  // namespace mfrt::scenes
