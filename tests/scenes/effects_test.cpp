// Effects on demand: a scene pays only for the effects it uses, and the render statistics
// show it. No surfaces -> no Embree surface query; no adaptivity -> no subdivision; no
// volume -> no ray-setup query or sample.
#include <gtest/gtest.h>

#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"

namespace mfrt::scenes {
namespace {

nlohmann::json smallDefault() {
  nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  applySetting(j, "camera.resolution", nlohmann::json::array({32, 24}));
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

}  // namespace
}  // namespace mfrt::scenes
