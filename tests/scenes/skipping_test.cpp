// Decoder-aware empty-space skipping through whole frames: images are bit-identical with
// skipping on, bounding-box-only and off, while blocks are skipped; hiding a label by a
// table change makes its blocks invisible from the ranges computed at load (no voxel re-read).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "accel/device.h"
#include "accel/region_scene.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"
#include "scenes/shadow_skipping.h"
#include "tests/support/films.h"
#include "volume/block_ranges.h"
#include "volume/opacity_bound.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"

namespace mfrt::scenes {
namespace {

bool identical(const core::Film& a, const core::Film& b) { return testing::identicalFilms(a, b); }

/// Renders `json` with each skipping mode and expects bit-identical films.
void expectSkippingInvariant(nlohmann::json json, const std::string& name, bool expectSkips) {
  applySetting(json, "camera.resolution", nlohmann::json::array({48, 36}));
  // The packet kernel (the default) groups samples per interval, and skipping changes the
  // intervals: its frames agree to float rounding, the scalar kernel's bit for bit (below).
  {
    std::vector<RenderResult> packets;
    for (const char* mode : {"decoder", "off"}) {
      applySetting(json, "integrator.emptySpaceSkipping", mode);
      packets.push_back(Renderer(parseScene(json.dump(), name)).render(RenderOptions{1, 16, {}, 0.0}));
    }
    double worst = 0.0;
    for (int y = 0; y < packets[0].film.height(); ++y)
      for (int x = 0; x < packets[0].film.width(); ++x) {
        const Vec4 d = glm::abs(packets[0].film.rgba(x, y) - packets[1].film.rgba(x, y));
        worst = std::max({worst, double(d.r), double(d.g), double(d.b), double(d.a)});
      }
    EXPECT_LT(worst, 2e-5) << name << ": packet kernel, decoder vs off";
  }
  applySetting(json, "integrator.simd", false);
  std::vector<RenderResult> results;
  for (const char* mode : {"decoder", "bounds", "off"}) {
    applySetting(json, "integrator.emptySpaceSkipping", mode);
    const Scene scene = parseScene(json.dump(), name);
    results.push_back(Renderer(scene).render(RenderOptions{1, 16, {}, 0.0}));
  }
  EXPECT_TRUE(identical(results[0].film, results[1].film)) << name << ": decoder vs bounds";
  EXPECT_TRUE(identical(results[0].film, results[2].film)) << name << ": decoder vs off";
  EXPECT_EQ(results[0].stats.subdivisions, results[1].stats.subdivisions);
  if (expectSkips) {
    EXPECT_GT(results[0].stats.skippedBlocks, 0u) << name;
    EXPECT_LT(results[0].stats.samples, results[1].stats.samples) << name;
  }
  EXPECT_LE(results[1].stats.samples, results[2].stats.samples) << name;
}

TEST(Skipping, DefaultSceneIsBitIdenticalAndSkips) {
  expectSkippingInvariant(readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json"),
                          std::string(MFRT_SOURCE_DIR) + "/scenes/default.json", true);
}

TEST(Skipping, AdaptiveSceneIsBitIdentical) {
  nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  applySetting(j, "integrator.maxSubdivisionDepth", 4);
  applySetting(j, "integrator.transparencyThreshold", 0.01);
  expectSkippingInvariant(j, std::string(MFRT_SOURCE_DIR) + "/scenes/default.json", true);
}

TEST(Skipping, MultiFieldSceneIsBitIdentical) {
  const std::string path = std::string(MFRT_SOURCE_DIR) + "/scenes/segmentation.json";
  expectSkippingInvariant(readSceneJson(path), path, false);
}

TEST(Skipping, SmokeVdbIsBitIdenticalAndSkips) {
  const std::string vdb = std::string(MFRT_SHARED_DATA_DIR) + "/vdb/smoke.vdb";
  if (!std::filesystem::exists(vdb)) GTEST_SKIP() << "needs ../shared/data/vdb/smoke.vdb (not shipped with mfrt)";
  // openvdb.org's smoke1 (density 0..5.7, voxel 0.476), as scenes/smoke.json rendered it before
  // the sample scenes moved to registry data.
  const nlohmann::json j = nlohmann::json::parse(R"({
    "camera": {"position": [-7.4, 46.0, 150.0], "lookAt": [-7.4, 40.0, 0.3], "fovY": 45,
               "resolution": [640, 480]},
    "volume": {"file": ")" + vdb + R"(", "grid": "density",
               "transferFunction": {"range": [0.0, 1.0],
                 "color": [[0.0, 0.35, 0.38, 0.45], [0.3, 0.75, 0.75, 0.78], [1.0, 1.0, 0.97, 0.92]],
                 "opacity": [[0.0, 0.0], [0.02, 0.0], [0.3, 0.08], [1.0, 0.35]]}},
    "integrator": {"step": 0.5}
  })");
  expectSkippingInvariant(j, std::string(MFRT_SOURCE_DIR) + "/scenes/smoke.json", true);
}

TEST(Skipping, BunnyCloudSceneIsBitIdenticalAndSkips) {
  const std::string vdb = std::string(MFRT_SOURCE_DIR) + "/data/bunny_cloud.vdb";
  if (!std::filesystem::exists(vdb)) GTEST_SKIP() << "needs data/bunny_cloud.vdb (tools/fetch-data.sh)";
  const std::string path = std::string(MFRT_SOURCE_DIR) + "/scenes/smoke.json";
  expectSkippingInvariant(readSceneJson(path), path, true);
}

TEST(VoxelAccess, NanoVdbRendersTheSameValuesAsOpenVdb) {
  nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  applySetting(j, "camera.resolution", nlohmann::json::array({48, 36}));
  std::vector<RenderResult> r;
  for (const char* access : {"nanovdb", "openvdb"}) {
    applySetting(j, "integrator.voxelAccess", access);
    r.push_back(Renderer(parseScene(j.dump(), "default.json")).render(RenderOptions{1, 16, {}, 0.0}));
  }
  EXPECT_EQ(r[0].stats.samples, r[1].stats.samples);
  double maxDiff = 0.0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 48; ++x) {
      const Vec4 d = glm::abs(r[0].film.rgba(x, y) - r[1].film.rgba(x, y));
      maxDiff = std::max({maxDiff, double(d.r), double(d.g), double(d.b), double(d.a)});
    }
  // Same voxels; only the float rounding of the trilinear weights differs.
  EXPECT_LT(maxDiff, 1e-4);
}

// The single-field path reads bricks by default: the same bits as NanoVDB (and the same
// samples), unlit and lit (the lit kernel also takes its analytic gradient from the bricks).
TEST(VoxelAccess, BricksRenderTheSameBitsAsNanoVdb) {
  for (const bool lit : {false, true}) {
    nlohmann::json j = nlohmann::json::parse(R"({
      "camera": {"position": [0.2, 0.5, 3], "lookAt": [0, 0, 0], "resolution": [40, 30]},
      "volume": {"procedural": {"type": "blobs", "voxelSize": 0.05, "cutoff": 0.01,
                                "blobs": [{"center": [-0.3, 0, 0], "radius": 0.4, "density": 1},
                                          {"center": [0.35, 0.1, 0.1], "radius": 0.3, "density": 0.8}]},
                 "transferFunction": {"range": [0, 1], "color": [[0, 0.2, 0.4, 1], [1, 1, 0.6, 0.2]],
                                      "opacity": [[0, 0], [1, 0.15]]}},
      "integrator": {"step": 0.37, "opacityUnit": 0.05}
    })");
    if (lit) {
      j["lights"] = nlohmann::json::parse(R"([{"type": "directional", "direction": [0.3, -1, -0.5]}])");
      j["volume"]["lighting"] = nlohmann::json::parse(R"({"emissive": 0.3, "diffuse": 0.8, "specular": 0.2})");
    }
    applySetting(j, "integrator.simd", false);  // the scalar kernel on both reads
    std::vector<RenderResult> r;
    for (const char* access : {"bricks", "nanovdb"}) {
      applySetting(j, "integrator.voxelAccess", access);
      r.push_back(Renderer(parseScene(j.dump(), "blobs.json")).render(RenderOptions{2, 8, {}, 0.0}));
    }
    EXPECT_GT(r[0].stats.samples, 1000u);
    EXPECT_EQ(r[0].stats.samples, r[1].stats.samples) << "lit " << lit;
    EXPECT_EQ(lit, r[0].stats.gradientEvaluations > 0);
    EXPECT_TRUE(identical(r[0].film, r[1].film)) << "lit " << lit;
  }
}

// The general decoder path reads a float field's cell from its bricks: the same bits as
// OpenVDB's accessor, in every classification order of the paper's worked examples.
TEST(VoxelAccess, MultiFieldDecoderScenesAreBitIdenticalWithBricks) {
  for (const char* name : {"rgba_volume.json", "two_scans.json", "segmentation.json", "luminance_alpha.json"}) {
    nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/" + name);
    applySetting(j, "camera.resolution", nlohmann::json::array({40, 30}));
    std::vector<RenderResult> r;
    for (const char* access : {"bricks", "openvdb"}) {
      applySetting(j, "integrator.voxelAccess", access);
      r.push_back(Renderer(parseScene(j.dump(), name)).render(RenderOptions{2, 8, {}, 0.0}));
    }
    EXPECT_GT(r[0].stats.samples, 100u) << name;
    EXPECT_EQ(r[0].stats.samples, r[1].stats.samples) << name;
    EXPECT_TRUE(identical(r[0].film, r[1].film)) << name;
  }
}

// One integer field (a CT or MRI scan as converted): the unlit fast path on its bricks gives
// the general decoder path's bits (OpenVDB reads).
TEST(VoxelAccess, SingleIntegerFieldFastPathIsBitIdentical) {
  const std::string json = R"({
    "camera": {"position": [0.3, 0.4, 3], "lookAt": [0, 0, 0], "resolution": [40, 30]},
    "volume": {"fields": [{"name": "scan", "interpolation": "trilinear",
                           "procedural": {"type": "spheres", "voxelSize": 0.05,
                              "spheres": [{"center": [0, 0, 0], "radius": 0.6, "label": 200},
                                          {"center": [0.3, 0.2, 0.1], "radius": 0.3, "label": 90}]}}],
               "decoder": {"L0": {"field": "scan", "table": {"range": [0, 255],
                                  "color": [[0, 0.2, 0.4, 1], [255, 1, 0.6, 0.2]],
                                  "opacity": [[0, 0], [255, 0.3]]}}}},
    "integrator": {"step": 0.41, "opacityUnit": 0.05}
  })";
  nlohmann::json j = nlohmann::json::parse(json);
  applySetting(j, "integrator.simd", false);  // the scalar fast path against the general one
  std::vector<RenderResult> r;
  for (const char* access : {"bricks", "openvdb"}) {
    applySetting(j, "integrator.voxelAccess", access);
    r.push_back(Renderer(parseScene(j.dump(), "spheres.json")).render(RenderOptions{2, 8, {}, 0.0}));
  }
  EXPECT_GT(r[0].stats.samples, 1000u);
  EXPECT_EQ(r[0].stats.samples, r[1].stats.samples);
  EXPECT_TRUE(identical(r[0].film, r[1].film));
}

/// Two label spheres (1 and 2) seen through the label table alone.
std::string labelScene(double alphaOfLabel2) {
  return R"({
    "camera": {"position": [0, 0, 4], "resolution": [32, 24]},
    "volume": {
      "fields": [{"name": "segment", "label": true,
                  "procedural": {"type": "spheres", "voxelSize": 0.05,
                                 "spheres": [{"center": [-0.6, 0, 0], "radius": 0.4, "label": 1},
                                             {"center": [0.6, 0, 0], "radius": 0.4, "label": 2}]}}],
      "decoder": {"L0": {"field": "segment",
                         "table": {"labels": [[1, 1, 0, 0, 0.3], [2, 0, 1, 0, )" +
         std::to_string(alphaOfLabel2) + R"(]], "default": [0, 0, 0, 0]}}}
    }
  })";
}

TEST(Skipping, HidingALabelMakesItsBlocksInvisibleWithoutReloading) {
  const Scene visible = parseScene(labelScene(0.3), "labels.json");
  const Scene hidden = parseScene(labelScene(0.0), "labels.json");
  ASSERT_TRUE(visible.volume->blockRanges);
  const volume::BlockRanges& ranges = *visible.volume->blockRanges;
  const Box3 bounds = visible.volume->fields->worldBounds();
  const volume::VisibleRegions both = volume::visibleRegions(ranges, *visible.volume->classifier, bounds);
  // The hidden-label decoder, evaluated on the first scene's ranges: no voxel is read again.
  const volume::VisibleRegions one = volume::visibleRegions(ranges, *hidden.volume->classifier, bounds);
  EXPECT_FALSE(both.fellBack);
  EXPECT_GT(both.visibleBlocks, 0u);
  EXPECT_LT(one.visibleBlocks, both.visibleBlocks * 3 / 4);
  EXPECT_GT(one.visibleBlocks, both.visibleBlocks / 4);
  // Every visible box of the hidden decoder lies on the label-1 side (x < 0 plus support).
  for (const Box3& b : one.worldBoxes) EXPECT_LT(b.lower.x, 0.0);
  // And the image with skipping equals the one without.
  nlohmann::json j = nlohmann::json::parse(labelScene(0.0));
  expectSkippingInvariant(j, "labels.json", true);
}

// Shadow rays (shadows.skipping, scenes/shadow_skipping.h): "auto" marches the bounding box
// where the box query saves few samples, and queries the boxes where a shadow ray crosses
// long empty stretches.
TEST(ShadowSkipping, AutoMarchesTheBoundsOfDenseMatterAndQueriesTheBoxesOfSparseFeatures) {
  const accel::Device device;
  core::Light light;
  light.kind = core::Light::Kind::Directional;
  light.direction = DVec3(-1.0, 0.0, 0.0);  // towards the light: +x
  // A unit cube in eight adjacent boxes: nothing outside them to skip.
  std::vector<Box3> dense;
  for (int i = 0; i < 8; ++i) {
    const DVec3 lo(0.5 * (i & 1), 0.5 * ((i >> 1) & 1), 0.5 * (i >> 2));
    dense.push_back(Box3{lo, lo + DVec3(0.5)});
  }
  const ShadowSkippingChoice d =
      chooseShadowSkipping(accel::RegionScene(device, dense), dense, {light}, 0.01);
  EXPECT_FALSE(d.boxes);
  EXPECT_NEAR(d.expectedSavedSamples, 0.0, 1e-6);
  // Two small boxes at opposite ends of x: a shadow ray from the first crosses 9.8 empty units
  // (980 steps) beyond the box it starts in, from the second none; half the pilots each.
  const std::vector<Box3> sparse = {Box3{DVec3(0.0), DVec3(0.1)}, Box3{DVec3(9.9, 0.0, 0.0), DVec3(10.0, 0.1, 0.1)}};
  const ShadowSkippingChoice s =
      chooseShadowSkipping(accel::RegionScene(device, sparse), sparse, {light}, 0.01);
  EXPECT_TRUE(s.boxes);
  EXPECT_GT(s.expectedSavedSamples, 300.0);
  EXPECT_LT(s.expectedSavedSamples, 700.0);
  // At a step 100 times coarser the same rays save ~5 samples: below the query's cost.
  EXPECT_FALSE(chooseShadowSkipping(accel::RegionScene(device, sparse), sparse, {light}, 1.0).boxes);
  // No light, or a single box (the query is its slab test): nothing to decide.
  EXPECT_TRUE(chooseShadowSkipping(accel::RegionScene(device, sparse), sparse, {}, 0.01).boxes);
}

/// The default scene lit by a directional light with shadow rays, at 48x36, one ray per pixel.
nlohmann::json litDefaultScene(const char* quadrature) {
  nlohmann::json j = readSceneJson(std::string(MFRT_SOURCE_DIR) + "/scenes/default.json");
  applySetting(j, "camera.resolution", nlohmann::json::array({48, 36}));
  applySetting(j, "filter.samples", 1);
  j["volume"]["lighting"] = {{"emissive", 0.3}, {"diffuse", 0.8}, {"specular", 0.2}};
  j["lights"] = nlohmann::json::parse(R"([{"type": "directional", "direction": [0.4, -1.0, -0.25]}])");
  j["shadows"] = {{"method", "rays"}, {"step", 2}};
  applySetting(j, "integrator.quadrature", quadrature);
  return j;
}

double worstDifference(const core::Film& a, const core::Film& b) {
  double worst = 0.0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const Vec4 d = glm::abs(a.rgba(x, y) - b.rgba(x, y));
      worst = std::max({worst, double(d.r), double(d.g), double(d.b), double(d.a)});
    }
  return worst;
}

TEST(ShadowSkipping, BoxesAndBoundsGiveTheSameShadows) {
  const auto render = [](nlohmann::json j, const char* skipping, bool simd) {
    applySetting(j, "shadows.skipping", skipping);
    applySetting(j, "integrator.simd", simd);
    return Renderer(parseScene(j.dump(), "default.json")).render(RenderOptions{1, 16, {}, 0.0});
  };
  // The Riemann rule samples the grid k step from the shaded point whatever the intervals,
  // and the samples outside the boxes have zero opacity: the same depth, bit for bit in the
  // scalar kernel; the packet kernel sums each packet's depths in double, lanes grouped
  // differently (float rounding).
  const nlohmann::json riemann = litDefaultScene("riemann");
  const RenderResult boxes = render(riemann, "boxes", false), bounds = render(riemann, "bounds", false);
  ASSERT_TRUE(boxes.shadowSkipping && bounds.shadowSkipping);
  EXPECT_TRUE(boxes.shadowSkipping->boxes);
  EXPECT_FALSE(bounds.shadowSkipping->boxes);
  EXPECT_GT(boxes.stats.shadowRays, 1000u);
  EXPECT_EQ(boxes.stats.shadowRays, bounds.stats.shadowRays);
  EXPECT_TRUE(identical(boxes.film, bounds.film));
  EXPECT_LT(worstDifference(render(riemann, "boxes", true).film, render(riemann, "bounds", true).film), 1e-6);
  // The linear rule samples each interval's ends too: cut at the box faces, a shadow ray's
  // trapezoids differ from the bounding box's by the shadow step's own discretisation.
  const nlohmann::json linear = litDefaultScene("linear");
  const double moved = worstDifference(render(linear, "boxes", false).film, render(linear, "bounds", false).film);
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(moved, 5e-3);
}

}  // namespace
}  // namespace mfrt::scenes
