// EXR metadata (scenes/render_metadata.h) read back through OpenImageIO: the camera matrices
// as pbrt-v4 and OpenEXR lay them out, version, render time and settings with their types.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/image_writer.h"
#include "scenes/mfrt.h"
#include "scenes/render_metadata.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

namespace mfrt::scenes {
namespace {

const core::MetadataValue* find(const core::ImageMetadata& m, std::string name) {
  const auto lower = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
  };
  for (const auto& [key, value] : m)
    if (lower(key) == lower(name)) return &value;
  return nullptr;
}

/// Row-major 4 x 4 (EXR m44f, pbrt's layout) times the column vector (p, 1).
DVec4 apply(const core::MetadataMatrix& m, const DVec3& p) {
  DVec4 out(0.0);
  for (int i = 0; i < 4; ++i)
    out[i] = m.rowMajor[4 * i] * p.x + m.rowMajor[4 * i + 1] * p.y + m.rowMajor[4 * i + 2] * p.z + m.rowMajor[4 * i + 3];
  return out;
}

class RenderMetadata : public ::testing::TestWithParam<const char*> {};

TEST_P(RenderMetadata, ExrHoldsCameraMatricesVersionTimeAndTypedSettings) {
  const std::string projection = GetParam();
  const std::string lens = projection == "perspective" ? R"("fovY": 35)" : R"("frameWidth": 3)";
  const Scene scene = parseScene(R"({
    "camera": {"projection": ")" + projection + R"(", "position": [1, 2, 6], "lookAt": [0.5, 0, 0],
               )" + lens + R"(, "resolution": [20, 10]},
    "meshes": [{"procedural": {"type": "quad", "size": 4}}],
    "integrator": {"maxSubdivisionDepth": 3, "step": 0.25},
    "filter": {"samples": 2, "neighbourThreshold": 0.1}
  })", "meta.json");
  const RenderResult r = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
  const std::string path = (std::filesystem::temp_directory_path() / ("mfrt-metadata-" + projection + ".exr")).string();
  core::writeImage(r.film, path, Vec3(0.0f), renderMetadata(scene, r));
  const core::ImageData image = core::readImage(path);
  std::filesystem::remove(path);
  const core::ImageMetadata& m = image.metadata;

  // Types as written: float, int, string, matrix -- not strings.
  const auto* time = find(m, "renderTimeSeconds");
  ASSERT_TRUE(time && std::holds_alternative<float>(*time));
  EXPECT_FLOAT_EQ(std::get<float>(*time), float(r.renderSeconds));
  const auto* spp = find(m, "samplesPerPixel");
  ASSERT_TRUE(spp && std::holds_alternative<int>(*spp));
  EXPECT_EQ(std::get<int>(*spp), 4);
  const auto* version = find(m, "mfrt:version");
  ASSERT_TRUE(version && std::holds_alternative<std::string>(*version));
  EXPECT_EQ(std::get<std::string>(*version), mfrt::version());
  const auto* depth = find(m, "mfrt:maxSubdivisionDepth");
  ASSERT_TRUE(depth && std::holds_alternative<int>(*depth));
  EXPECT_EQ(std::get<int>(*depth), 3);
  const auto* step = find(m, "mfrt:stepVoxels");
  ASSERT_TRUE(step && std::holds_alternative<float>(*step));
  EXPECT_EQ(std::get<float>(*step), 0.25f);
  const auto* threshold = find(m, "mfrt:neighbourThreshold");
  ASSERT_TRUE(threshold && std::holds_alternative<float>(*threshold));
  EXPECT_EQ(std::get<float>(*threshold), 0.1f);
  const auto* rule = find(m, "mfrt:adaptive");
  ASSERT_TRUE(rule && std::holds_alternative<std::string>(*rule));
  EXPECT_EQ(std::get<std::string>(*rule), "transparencyDifference");

  const auto* toCamera = find(m, "worldToCamera");
  const auto* toNdc = find(m, "worldToNDC");
  ASSERT_TRUE(toCamera && std::holds_alternative<core::MetadataMatrix>(*toCamera));
  ASSERT_TRUE(toNdc && std::holds_alternative<core::MetadataMatrix>(*toNdc));
  const core::MetadataMatrix& c = std::get<core::MetadataMatrix>(*toCamera);
  const core::MetadataMatrix& n = std::get<core::MetadataMatrix>(*toNdc);
  // pbrt's camera space: the eye at the origin, lookAt straight ahead on +z at its distance.
  const DVec3 eye(1, 2, 6), target(0.5, 0, 0);
  const DVec4 e = apply(c, eye), t = apply(c, target);
  EXPECT_LT(glm::length(DVec3(e)), 1e-5);
  EXPECT_NEAR(t.x, 0.0, 1e-5);
  EXPECT_NEAR(t.y, 0.0, 1e-5);
  EXPECT_NEAR(t.z, glm::length(target - eye), 1e-5);
  // Above the eye in world (+y, up) is +y in camera space.
  EXPECT_GT(apply(c, eye + DVec3(0, 1, 0)).y, 0.5);
  // worldToNDC: a point on pixel (x, y)'s centre ray lands on ((x + 1/2) / W, (y + 1/2) / H)
  // (OpenEXR's NDC: (0, 0) the top-left corner, y down).
  for (const auto& [px, py] : {std::pair{0, 0}, {19, 9}, {7, 3}}) {
    const core::Ray ray = scene.camera.generateRay(px + 0.5, py + 0.5);
    const DVec4 h = apply(n, ray.origin + 4.0 * ray.direction);
    EXPECT_NEAR(h.x / h.w, (px + 0.5) / 20.0, 2e-6) << px << "," << py;
    EXPECT_NEAR(h.y / h.w, (py + 0.5) / 10.0, 2e-6) << px << "," << py;
    if (projection == "perspective") {
      const double z = h.z / h.w;  // pbrt's perspective depth: in (0, 1), growing with distance
      EXPECT_GT(z, 0.99);
      EXPECT_LT(z, 1.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cameras, RenderMetadata, ::testing::Values("perspective", "orthographic"));

TEST(RenderMetadata, FormatsWithoutTypedAttributesGetText) {
  const Scene scene = parseScene(R"({"camera": {"position": [0, 0, 3], "resolution": [4, 3]},
    "meshes": [{"procedural": {"type": "quad", "size": 4}}]})", "meta.json");
  const RenderResult r = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
  const std::string path = (std::filesystem::temp_directory_path() / "mfrt-metadata.png").string();
  core::writeImage(r.film, path, Vec3(0.0f), renderMetadata(scene, r));
  const core::ImageData image = core::readImage(path);
  std::filesystem::remove(path);
  const auto* version = find(image.metadata, "mfrt:version");
  ASSERT_TRUE(version && std::holds_alternative<std::string>(*version));
  EXPECT_EQ(std::get<std::string>(*version), mfrt::version());
  const auto* step = find(image.metadata, "mfrt:stepVoxels");
  ASSERT_TRUE(step && std::holds_alternative<std::string>(*step));
  EXPECT_EQ(std::stof(std::get<std::string>(*step)), float(scene.integrator.stepVoxels));
}

}  // namespace
}  // namespace mfrt::scenes
