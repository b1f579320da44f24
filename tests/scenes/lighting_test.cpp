// Lighting and hybrid scenes (issue 6) against analytic answers: normal-weighted modulation
// (eq. 14-15) at its identity and on a linear ramp, clip planes, semi-transparent and
// closed surfaces, grazing rays on a shared edge, and the work counters that show an
// unused effect costs nothing (no gradient unlit, no shadow ray without shadows).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "accel/device.h"
#include "accel/surface_scene.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/support/films.h"
#include "tests/support/test_scenes.h"

namespace mfrt::scenes {
namespace {

RenderResult renderScene(const std::string& json) { return testing::renderSceneText(json, "lighting.json"); }

/// Blobs in the single-field form or as a two-field volume in `classification` order.
std::string blobScene(const std::string& volumeExtra, const std::string& sceneExtra,
                      bool multiField, const std::string& classification) {
  const std::string blobs = testing::twoBlobsProcedural();
  const std::string table = R"({"range": [0, 1], "color": [[0, 0.2, 0.5, 1], [1, 1, 0.8, 0.3]],
      "opacity": [[0, 0], [0.05, 0], [1, 0.3]]})";
  std::string volume;
  if (!multiField) {
    volume = R"({"procedural": )" + blobs + R"(, "transferFunction": )" + table +
             R"(, "classification": ")" + classification + "\"" + volumeExtra + "}";
  } else {
    volume = R"({"fields": [{"name": "density", "procedural": )" + blobs + R"(},
                {"name": "tint", "procedural": {"type": "ramp", "name": "tint", "voxelSize": 0.05,
                  "lower": [-1, -1, -1], "upper": [1, 1, 1], "origin": [-1, 0, 0], "length": 2}}],
      "decoder": {"L0": {"field": "density", "table": )" + table + R"(},
                  "L1": {"field": "tint", "table": {"range": [0, 1], "rgba": [[0, 1, 0.5, 0.5, 1], [1, 0.5, 1, 1, 1]]}},
                  "op10": "multiply"},
      "classification": ")" + classification + "\"" + volumeExtra + "}";
  }
  // The scalar kernel: lit and unlit frames are compared bit for bit, and only unlit
  // intervals would take the packet kernel (float arithmetic).
  return R"({"camera": {"position": [0.3, 0.4, 3], "lookAt": [0, 0, 0], "fovY": 40, "resolution": [24, 18]},
    "integrator": {"simd": false}, "volume": )" + volume + sceneExtra + "}";
}

const char* kLight = R"(, "lights": [{"type": "directional", "direction": [-1, -1, -1], "intensity": 2},
                                     {"type": "point", "position": [2, 1, 2], "color": [1, 0.5, 0.2]}])";

using testing::expectSameFilm;

TEST(NormalWeightedModulation, IdentityConstantsGiveTheUnlitImage) {
  const std::string identity =
      R"(, "lighting": {"emissive": 1, "diffuse": 0, "specular": 0})";
  for (bool multi : {false, true})
    for (const char* order : {"interpolateThenClassify", "classifyThenInterpolate", "mixed"})
      for (const char* shadows : {"", R"(, "shadows": {"method": "rays"})"}) {
        SCOPED_TRACE(std::string(order) + (multi ? " multi-field" : " single-field") + shadows);
        const RenderResult unlit = renderScene(blobScene("", "", multi, order));
        const RenderResult lit = renderScene(blobScene(identity, std::string(kLight) + shadows, multi, order));
        expectSameFilm(unlit.film, lit.film);
        EXPECT_EQ(unlit.stats.gradientEvaluations, 0u);
        EXPECT_EQ(unlit.stats.shadowRays, 0u);
        EXPECT_GT(lit.stats.gradientEvaluations, 0u);
        EXPECT_LE(lit.stats.gradientEvaluations, lit.stats.samples);
        if (*shadows) EXPECT_GT(lit.stats.shadowRays, 0u);
        else EXPECT_EQ(lit.stats.shadowRays, 0u);
      }
}

TEST(NormalWeightedModulation, LitScenesDifferFromUnlit) {
  const RenderResult unlit = renderScene(blobScene("", "", false, "interpolateThenClassify"));
  const RenderResult lit = renderScene(blobScene(R"(, "lighting": {})", kLight, false, "interpolateThenClassify"));
  double diff = 0.0;
  for (int y = 0; y < unlit.film.height(); ++y)
    for (int x = 0; x < unlit.film.width(); ++x)
      diff += std::abs(unlit.film.rgba(x, y).r - lit.film.rgba(x, y).r);
  EXPECT_GT(diff, 0.1);
  // Opacity is not modulated without the opacity G switch: T is unchanged.
  for (int y = 0; y < unlit.film.height(); ++y)
    for (int x = 0; x < unlit.film.width(); ++x)
      EXPECT_EQ(unlit.film.transparency(x, y), lit.film.transparency(x, y));
}

/// White medium of constant opacity `alpha` per voxel whose field is a linear ramp along
/// `dir` (gradient dir / 4); orthographic rays along +z, the integral clipped to z in
/// [-0.5, 0.5] by two planes so only the ramp's interior (constant gradient) is seen.
std::string rampScene(const std::string& gradient, const std::string& lightDirection,
                      const std::string& edge = "") {
  return R"({"camera": {"projection": "orthographic", "position": [0, 0, -3], "lookAt": [0, 0, 0],
               "frameWidth": 0.4, "resolution": [4, 4]},
    "volume": {"procedural": {"type": "ramp", "voxelSize": 0.05, "lower": [-1, -1, -1], "upper": [1, 1, 1],
                              "origin": [-1, -1, 0], "direction": [1, 1, 0], "length": 4},
               "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0.05], [1, 0.05]]},
               "lighting": {"gradient": ")" + gradient + R"(", "emissive": 0, "diffuse": 1, "specular": 0)" + edge + R"(}},
    "lights": [{"type": "directional", "direction": )" + lightDirection + R"(}],
    "clip": [{"point": [0, 0, -0.5], "normal": [0, 0, 1]}, {"point": [0, 0, 0.5], "normal": [0, 0, -1]}],
    "integrator": {"terminationTransparency": 0}})";
}

TEST(NormalWeightedModulation, LambertTermOfALinearRampMatchesTheAnalyticNormal) {
  const DVec3 travel = glm::normalize(DVec3(0.8, 0.3, 0.5));
  const DVec3 nHat = -glm::normalize(DVec3(1, 1, 0));  // n = -grad v
  const double lambert = std::max(0.0, glm::dot(nHat, -travel));
  ASSERT_GT(lambert, 0.2);
  const double a = double(float(0.05));
  const double expectedT = std::pow(1.0 - a, 1.0 / 0.05);  // 1 world unit = 20 voxels
  const std::string dir = "[0.8, 0.3, 0.5]";
  for (const char* method : {"analytic", "centralDifference"}) {
    SCOPED_TRACE(method);
    const RenderResult r = renderScene(rampScene(method, dir));
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        EXPECT_NEAR(r.film.transparency(x, y), expectedT, 1e-6);
        const Vec4 c = r.film.rgba(x, y);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], lambert * (1.0 - expectedT), 1e-5);
      }
    EXPECT_GT(r.stats.gradientEvaluations, 0u);
  }
  // A light from behind the normal: no diffuse light, black (one-sided by default) ...
  const RenderResult back = renderScene(rampScene("analytic", "[-0.8, -0.3, -0.5]"));
  EXPECT_NEAR(back.film.rgba(1, 1).r, 0.0, 1e-7);
}

TEST(NormalWeightedModulation, OpacityEdgeWeightScalesAlphaByTheGradientLength) {
  // G1(n) = k n with n = |grad v| = 1/4 and k = 2: a' = a / 2, eq. (14).
  const RenderResult r =
      renderScene(rampScene("analytic", "[0.8, 0.3, 0.5]", R"(, "edgeWeight": {"opacity": 2})"));
  const double a = double(float(0.05)) * 0.5;
  EXPECT_NEAR(r.film.transparency(1, 1), std::pow(1.0 - a, 20.0), 1e-5);
}

/// The shared slab (tests/support/test_scenes.h) at step 1; `extra` adds scene keys.
std::string slabScene(double alpha, const std::string& extra) {
  return testing::slabScene(alpha, 1.0, "", extra);
}

TEST(ClipPlane, StopsTheIntegralExactlyAtThePlane) {
  const double a = double(float(0.2));
  for (double z : {-0.2345, 0.1, 0.4321}) {
    const std::string plane = R"(, "clip": [{"point": [0, 0, )" + std::to_string(z) +
                              R"(], "normal": [0, 0, -1]}])";
    const Scene scene = parseScene(slabScene(0.2, plane), "clip.json");
    const Renderer renderer(scene);
    const RenderResult r = renderer.render(RenderOptions{1, 16, {}, 0.0});
    const double length = z + 0.5;
    const double expectedT = std::pow(1.0 - a, length / 0.05);
    EXPECT_NEAR(r.film.transparency(2, 1), expectedT, 1e-6) << z;
    EXPECT_NEAR(r.film.rgba(2, 1).r, 1.0 - expectedT, 1e-6) << z;
    EXPECT_NEAR(r.film.rgba(2, 1).g, 0.0, 1e-12);
    const Renderer::PixelReference ref = renderer.referencePixel(2, 1);
    EXPECT_NEAR(ref.transparency, expectedT, 1e-5) << z;
  }
  // A plane the whole volume lies behind removes it.
  const RenderResult none = renderScene(
      slabScene(0.2, R"(, "clip": [{"point": [0, 0, 5], "normal": [0, 0, 1]}])"));
  EXPECT_EQ(none.film.transparency(1, 1), 1.0f);
  EXPECT_EQ(none.stats.samples, 0u);
}

/// Writes an axis-aligned box [lo, hi] as a closed 12-triangle OBJ; returns its path.
std::string writeBoxObj(const std::string& name, const DVec3& lo, const DVec3& hi) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream out(path);
  for (int i = 0; i < 8; ++i)
    out << "v " << ((i & 1) ? hi.x : lo.x) << " " << ((i & 2) ? hi.y : lo.y) << " "
        << ((i & 4) ? hi.z : lo.z) << "\n";
  // Faces as quads of corner indices (1-based), split into triangles by assimp.
  const int faces[6][4] = {{1, 3, 4, 2}, {5, 6, 8, 7}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 5, 7, 3}, {2, 4, 8, 6}};
  for (const auto& f : faces) out << "f " << f[0] << " " << f[1] << " " << f[2] << " " << f[3] << "\n";
  return path;
}

TEST(ClipMesh, KeepsTheVolumeInsideOrOutsideAClosedMeshExactly) {
  const double a = double(float(0.2));
  const auto T = [&](double length) { return std::pow(1.0 - a, length / 0.05); };
  const std::string cube = writeBoxObj("mfrt-clip-cube.obj", DVec3(-0.3, -0.3, 0.1), DVec3(0.3, 0.3, 0.5));
  const std::string clip = R"(, "clip": [{"mesh": {"file": ")" + cube + R"("}, "keep": "inside"}])";
  const RenderResult inside = renderScene(slabScene(0.2, clip));
  EXPECT_NEAR(inside.film.transparency(1, 2), T(0.4), 1e-6);  // z in [0.1, 0.5]
  EXPECT_NEAR(inside.film.rgba(1, 2).r, 1.0 - T(0.4), 1e-6);
  const std::string outsideClip = R"(, "clip": [{"mesh": {"file": ")" + cube +
                                  R"("}}, {"point": [0, 0, 0.8], "normal": [0, 0, -1]}])";
  const RenderResult outside = renderScene(slabScene(0.2, outsideClip));
  EXPECT_NEAR(outside.film.transparency(1, 2), T(0.6) * T(0.3), 1e-6);  // [-0.5, 0.1] + [0.5, 0.8]
  // The camera inside the clip mesh: parity starts inside.
  const std::string around = writeBoxObj("mfrt-clip-around.obj", DVec3(-0.3, -0.3, -0.7), DVec3(0.3, 0.3, 0.3));
  const RenderResult fromInside = renderScene(
      slabScene(0.2, R"(, "clip": [{"mesh": {"file": ")" + around + R"("}, "keep": "inside"}])"));
  EXPECT_NEAR(fromInside.film.transparency(2, 1), T(0.8), 1e-6);  // z in [-0.5, 0.3]
}

TEST(Surfaces, SemiTransparentSurfaceInsideAHomogeneousVolume) {
  // Volume (red, T1 over 0.6), a green quad of opacity o, more volume (T2 over 0.4), an opaque
  // blue quad. Headlight cosine 1: shaded colour = material colour.
  const double o = 0.35;
  const std::string quads = R"(, "meshes": [
      {"procedural": {"type": "quad", "size": 1}, "transform": {"translate": [0, 0, 0.1]},
       "color": [0, 1, 0], "material": {"opacity": )" + std::to_string(o) + R"(}},
      {"procedural": {"type": "quad", "size": 1}, "transform": {"translate": [0, 0, 0.5]}, "color": [0, 0, 1]}])";
  const RenderResult r = renderScene(slabScene(0.1, quads));
  const double a = double(float(0.1));
  const double t1 = std::pow(1.0 - a, 0.6 / 0.05), t2 = std::pow(1.0 - a, 0.4 / 0.05);
  const Vec4 c = r.film.rgba(1, 2);
  EXPECT_NEAR(c.r, (1 - t1) + t1 * (1 - o) * (1 - t2), 1e-5);
  EXPECT_NEAR(c.g, t1 * o, 1e-5);
  EXPECT_NEAR(c.b, t1 * (1 - o) * t2, 1e-5);
  EXPECT_EQ(r.film.transparency(1, 2), 0.0f);
  EXPECT_EQ(r.stats.surfaceLayers, r.stats.rays);
}

TEST(Surfaces, CoincidentDuplicateSurfacesCountOnce) {
  const double o = 0.5;
  const std::string quad = R"({"procedural": {"type": "quad", "size": 1}, "transform": {"translate": [0, 0, 0.1]},
       "color": [0, 1, 0], "material": {"opacity": 0.5}})";
  const RenderResult one = renderScene(slabScene(0.1, ", \"meshes\": [" + quad + "]"));
  const RenderResult two = renderScene(slabScene(0.1, ", \"meshes\": [" + quad + ", " + quad + "]"));
  expectSameFilm(one.film, two.film);
  const double a = double(float(0.1));
  const double t1 = std::pow(1.0 - a, 0.6 / 0.05);
  EXPECT_NEAR(one.film.rgba(1, 1).g, t1 * o, 1e-5);
}

TEST(Surfaces, AClosedMeshAroundAVolumeStopsEveryRayFromOutside) {
  const std::string sphere = R"(, "meshes": [{"procedural": {"type": "sphere", "radius": 1.5, "segments": 32},
                                              "color": [0.2, 0.9, 0.3]}])";
  const std::string camera = R"({"camera": {"projection": "orthographic", "position": [0.2, 0.3, 4],
      "frameWidth": 1.6, "resolution": [16, 16]}, )";
  const std::string volume = R"("volume": {"procedural": {"type": "blobs", "voxelSize": 0.05, "cutoff": 0.05,
      "blobs": [{"center": [0, 0, 0], "radius": 0.6}]},
      "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]]}})";
  const RenderResult with = renderScene(camera + volume + sphere + "}");
  const RenderResult without = renderScene(camera + sphere.substr(2) + "}");
  EXPECT_EQ(with.stats.surfaceHits, with.stats.rays);
  EXPECT_EQ(with.stats.samples, 0u);
  expectSameFilm(with.film, without.film);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) EXPECT_EQ(with.film.transparency(x, y), 0.0f);
}

TEST(Surfaces, RaysGrazingASharedEdgeAllHit) {
  accel::Device device;
  core::TriangleMesh quad;
  quad.positions = {{-0.5f, -0.5f, 0.0f}, {0.5f, -0.5f, 0.0f}, {0.5f, 0.5f, 0.0f}, {-0.5f, 0.5f, 0.0f}};
  quad.indices = {0, 1, 2, 0, 2, 3};  // shared edge 0-2, the diagonal x = y
  const accel::SurfaceScene scene(device, {&quad});
  int misses = 0;
  for (int i = 1; i < 2000; ++i) {
    const double s = -0.5 + i / 2000.0;
    for (const DVec3& d : {DVec3(0, 0, -1), glm::normalize(DVec3(1, 1, -0.01)),
                           glm::normalize(DVec3(-1, -1, -0.3)), glm::normalize(DVec3(0.2, -0.7, -1))}) {
      const core::Ray ray{DVec3(s, s, 0.0) - 2.0 * d, d};
      misses += !scene.intersect(ray, 0.0, 10.0).hit();
    }
  }
  EXPECT_EQ(misses, 0);
}

TEST(Shadows, AnOpaqueOccluderDarkensTheSurfaceBehindIt) {
  // A floor quad lit from above; a smaller opaque quad between light and floor.
  const std::string scene = R"({"camera": {"projection": "orthographic", "position": [0, 3, 0.001],
      "lookAt": [0, 0, 0], "up": [0, 0, -1], "frameWidth": 2, "resolution": [8, 8]},
    "meshes": [{"procedural": {"type": "quad", "size": 4}, "transform": {"rotate": [-90, 1, 0, 0]}, "color": [1, 1, 1],
                "material": {"ambient": 0}},
               {"procedural": {"type": "quad", "size": 0.5}, "transform": {"translate": [0, 1, 0], "rotate": [-90, 1, 0, 0]},
                "color": [1, 1, 1], "material": {"ambient": 0}}],
    "lights": [{"type": "directional", "direction": [1, -1, 0]}])";
  const RenderResult lit = renderScene(scene + "}");
  const RenderResult shadowed = renderScene(scene + R"(, "shadows": {"method": "rays"}})");
  EXPECT_EQ(lit.stats.shadowRays, 0u);
  EXPECT_GT(shadowed.stats.shadowRays, 0u);
  // Light at 45 degrees: the occluder at height 1 shadows the floor at x in [0.75, 1.25].
  const double cosine = std::sqrt(0.5);
  EXPECT_NEAR(shadowed.film.rgba(0, 3).r, cosine, 1e-5);  // x = -0.875: lit
  EXPECT_NEAR(lit.film.rgba(7, 3).r, cosine, 1e-5);
  EXPECT_NEAR(shadowed.film.rgba(7, 3).r, 0.0, 1e-7);      // x = 0.875: in the shadow
}

TEST(Shadows, VolumeShadowOnASurfaceIsItsTransmittance) {
  // Light straight down through a homogeneous slab onto a floor: floor brightness = T of the
  // slab along the light, by shadow rays and (approximately) by the shadow field.
  const std::string base = R"({"camera": {"projection": "orthographic", "position": [0, 3, 0.001],
      "lookAt": [0, 0, 0], "up": [0, 0, -1], "frameWidth": 0.4, "resolution": [4, 4]},
    "volume": {"procedural": {"type": "box", "voxelSize": 0.05, "lower": [-1, 0.5, -1], "upper": [1, 1.5, 1]},
               "transferFunction": {"range": [0, 1], "color": [[0, 0, 0, 0]], "opacity": [[0, 0], [1, 0.02]]}},
    "meshes": [{"procedural": {"type": "quad", "size": 4}, "transform": {"rotate": [-90, 1, 0, 0]}, "color": [1, 1, 1],
                "material": {"ambient": 0}}],
    "lights": [{"type": "directional", "direction": [0, -1, 0]}],
    "integrator": {"terminationTransparency": 0})";
  const RenderResult none = renderScene(base + "}");
  const RenderResult rays = renderScene(base + R"(, "shadows": {"method": "rays", "step": 0.5}})");
  const RenderResult field = renderScene(base + R"(, "shadows": {"method": "field", "fieldResolution": 32}})");
  // Unshadowed, the floor (shade 1) is seen through the slab: C = T of the slab along the
  // view, which is also its T along the light.
  const double tVolume = none.film.rgba(1, 1).r;
  ASSERT_GT(tVolume, 0.3);
  ASSERT_LT(tVolume, 0.9);
  const double floorRays = rays.film.rgba(1, 1).r / tVolume;
  const double floorField = field.film.rgba(1, 1).r / tVolume;
  EXPECT_NEAR(floorRays, tVolume, 2e-3);
  EXPECT_NEAR(floorField, tVolume, 2e-2);
}

}  // namespace
}  // namespace mfrt::scenes
