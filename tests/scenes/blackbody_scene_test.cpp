// `volume.blackbody` through the scene loader and the renderer: a black absorbing box
// (density) inside a larger box of constant temperature (both procedural fields), seen
// orthographically through its middle. Each pixel shows exactly emissionScale x
// blackbodyRgb((value - temperatureOffset) x temperatureScale) x (1 - T), to 1e-4 of Le (the
// table's interpolation and the film's float); without `blackbody` the same scene is black
// with the same T. The shorthand's `grid` and bad keys give located errors.
#include <gtest/gtest.h>

#include "core/blackbody.h"
#include "core/errors.h"
#include "scenes/scene_loader.h"
#include "tests/support/test_scenes.h"

namespace mfrt::scenes {
namespace {

std::string fireScene(const std::string& blackbody) {
  return R"({"camera": {"projection": "orthographic", "position": [0, 0, -3], "lookAt": [0, 0, 0],
               "frameWidth": 0.4, "resolution": [4, 4]},
    "filter": {"samples": 1},
    "integrator": {"opacityModel": "extinction", "extinctionScale": 2, "terminationTransparency": 0},
    "volume": {
      "fields": [
        {"name": "density", "procedural": {"type": "box", "voxelSize": 0.05, "lower": [-0.5, -0.5, -0.5], "upper": [0.5, 0.5, 0.5]}},
        {"name": "temperature", "procedural": {"type": "box", "voxelSize": 0.05, "lower": [-0.9, -0.9, -0.9], "upper": [0.9, 0.9, 0.9], "value": 3000}}
      ],
      "decoder": {"L0": {"field": "density", "table": {"range": [0, 1], "entries": [[0, 0, 0, 0], [0, 0, 0, 0.5]]}}},
      "classification": "interpolateThenClassify")" + blackbody + "}}";
}

TEST(BlackbodyScene, PixelsGlowWithPlancksColourTimesOpacity) {
  const RenderResult dark = mfrt::testing::renderSceneText(fireScene(""), "fire.json");
  const RenderResult lit = mfrt::testing::renderSceneText(
      fireScene(R"(, "blackbody": {"field": "temperature", "temperatureScale": 0.5, "temperatureOffset": 200, "emissionScale": 3})"),
      "fire.json");
  const DVec3 le = 3.0 * core::blackbodyRgb((3000.0 - 200.0) * 0.5);  // 1400 K
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const float t = dark.film.transparency(x, y);
      ASSERT_GT(t, 0.2f);
      ASSERT_LT(t, 0.5f);
      EXPECT_EQ(lit.film.transparency(x, y), t);
      EXPECT_EQ(dark.film.rgba(x, y).r, 0.0f);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(lit.film.rgba(x, y)[a], le[a] * (1.0 - t), 1e-4 * le.x) << x << "," << y << " channel " << a;
    }
  EXPECT_GT(lit.film.rgba(1, 1).r, 5.0f * lit.film.rgba(1, 1).g);  // 1400 K: red (r/g about 9)
}

TEST(BlackbodyScene, ErrorsNameTheKey) {
  try {
    parseScene(fireScene(R"(, "blackbody": {"field": "heat"})"), "fire.json");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("fire.json: /volume/blackbody/field: no field named 'heat'"), std::string::npos)
        << e.what();
  }
  try {
    parseScene(fireScene(R"(, "blackbody": {"field": "temperature", "temperatureScale": 0})"), "fire.json");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/volume/blackbody/temperatureScale"), std::string::npos) << e.what();
  }
  try {
    parseScene(fireScene(R"(, "blackbody": {"field": "temperature", "emission": 1})"), "fire.json");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("emission"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mfrt::scenes
