// Settings by dotted key: nested objects are created, arrays indexed, bad paths rejected.
#include <gtest/gtest.h>

#include "core/errors.h"
#include "scenes/scene_patch.h"

namespace mfrt::scenes {
namespace {

TEST(ScenePatch, SetsNestedKeysAndArrayElements) {
  nlohmann::json j = nlohmann::json::parse(R"({"integrator": {"step": 1}, "meshes": [{"color": [1, 1, 1]}]})");
  applySetting(j, "integrator.step", 0.25);
  applySetting(j, "integrator.maxSubdivisionDepth", 4);
  applySetting(j, "meshes.0.color", nlohmann::json::array({0, 1, 0}));
  applySetting(j, "output.path", "x.exr");
  EXPECT_DOUBLE_EQ(j["integrator"]["step"].get<double>(), 0.25);
  EXPECT_EQ(j["integrator"]["maxSubdivisionDepth"].get<int>(), 4);
  EXPECT_EQ(j["meshes"][0]["color"][1].get<int>(), 1);
  EXPECT_EQ(j["output"]["path"].get<std::string>(), "x.exr");
}

TEST(ScenePatch, RejectsBadPaths) {
  nlohmann::json j = nlohmann::json::parse(R"({"integrator": {"step": 1}, "meshes": []})");
  EXPECT_THROW(applySetting(j, "integrator.step.x", 1), SceneError);
  EXPECT_THROW(applySetting(j, "meshes.0.color", 1), SceneError);
  EXPECT_THROW(applySetting(j, "meshes.first", 1), SceneError);
  EXPECT_THROW(applySetting(j, "", 1), SceneError);
  EXPECT_THROW(applySetting(j, "integrator..step", 1), SceneError);
}

TEST(ScenePatch, ParsesValuesAsJsonOrString) {
  EXPECT_TRUE(parseSettingValue("0.5").is_number());
  EXPECT_TRUE(parseSettingValue("[1, 2]").is_array());
  EXPECT_TRUE(parseSettingValue("true").is_boolean());
  EXPECT_EQ(parseSettingValue("classifyThenInterpolate").get<std::string>(), "classifyThenInterpolate");
  EXPECT_EQ(parseSettingValue("\"1\"").get<std::string>(), "1");
}

TEST(ScenePatch, SamplesPerPixelIsNxNRaysInEveryPixel) {
  nlohmann::json j = nlohmann::json::parse(R"({"camera": {}})");
  applySamplesPerPixel(j, 16);  // no filter: a box with 4 x 4 rays
  EXPECT_EQ(j["filter"], nlohmann::json::parse(R"({"samples": 4})"));
  j = nlohmann::json::parse(R"({"filter": {"type": "gaussian", "sigma": 0.7, "samples": 3, "neighbourThreshold": 0.1}})");
  applySamplesPerPixel(j, 1);  // kernel kept, neighbour rule dropped
  EXPECT_EQ(j["filter"], nlohmann::json::parse(R"({"type": "gaussian", "sigma": 0.7, "samples": 1})"));
  for (long long bad : {0ll, 2ll, 15ll, 4097ll, 65ll * 65ll})
    EXPECT_THROW(applySamplesPerPixel(j, bad), SceneError) << bad;
  j = nlohmann::json::parse(R"({"filter": {"type": "tensor"}})");
  EXPECT_THROW(applySamplesPerPixel(j, 4), SceneError);
}

}  // namespace
}  // namespace mfrt::scenes
