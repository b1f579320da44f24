// The paper's shadow field combined in the decoder (section 2, c' = (1 - s) c): the field
// computed at load by the slice sweep (volume/shadow_field.h) against the transparency a
// fine shadow-ray march finds from the same voxel towards the light, the decoder image
// against the lit model that computes the same thing with shadow rays, and the load errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"
#include "scenes/effects.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"
#include "volume/volume_integrator.h"

namespace mfrt::scenes {
namespace {

/// `s` with the first `from` replaced by `to` (which must be there).
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

constexpr const char* kShadowSlot =
    R"("L1": {"field": "shadow", "table": {"range": [0, 1], "rgba": [[0, 1, 1, 1, 1], [1, 0, 0, 0, 1]]}},
        "op10": "multiply")";

/// Two blobs and the shadow field of a directional light travelling along `direction`.
std::string shadowScene(const std::string& direction, const std::string& extra = "") {
  return R"({"camera": {"position": [0, 0, 3], "lookAt": [0, 0, 0], "fovY": 40, "resolution": [32, 24]},
    "lights": [{"type": "directional", "direction": )" + direction + R"(}],
    "volume": {"fields": [
        {"name": "density", "procedural": {"type": "blobs", "voxelSize": 0.05, "cutoff": 0.01,
          "blobs": [{"center": [-0.3, 0, 0], "radius": 0.4}, {"center": [0.35, 0.1, 0.1], "radius": 0.3, "density": 0.8}]}},
        {"name": "shadow", "shadow": {"light": 0}}],
      "decoder": {
        "L0": {"field": "density", "table": {"range": [0, 1], "color": [[0, 1, 0.8, 0.6]],
                                             "opacity": [[0, 0], [0.05, 0], [1, 0.25]]}},
        )" + std::string(kShadowSlot) + R"(},
      "classification": "interpolateThenClassify")" + extra + "}}";
}

/// s of the shadow field at world point p: a classifier whose only table maps s to alpha.
double shadowAt(const Scene& scene, const DVec3& p) {
  const auto fields = scene.volume->fields;
  const std::size_t f = *fields->findField("shadow");
  volume::CascadedDecoder::Tables tables;
  tables[0] = volume::LookupTable::fromControlPoints(
      0.0, 1.0, {{0.0, Vec4(1, 1, 1, 0)}, {1.0, Vec4(1, 1, 1, 1)}}, 16);
  const volume::VolumeClassifier probe(*fields, std::make_shared<volume::CascadedDecoder>(tables),
                                       {int(f), -1, -1, -1},
                                       volume::ClassificationOrder::InterpolateThenClassify);
  volume::VolumeIntegrator integrator(*fields, probe, volume::OpticalModel{});
  return integrator.classifyAt(p).alpha;
}

/// 1 - T from p towards the light by a fine fixed-step march through the scene's volume (the
/// shadow slot's alpha is 1, so the scene's opacity is the density's).
double marchedShadow(const Scene& scene, const DVec3& p, const DVec3& lightDirection) {
  volume::OpticalModel model;
  model.opacityUnit = scene.worldOpacityUnit();
  volume::VolumeIntegrator integrator(*scene.volume->fields, *scene.volume->classifier, model);
  core::MarchSettings march;
  march.step = 0.02 * scene.volume->fields->voxelSize();
  march.terminationTransparency = 0.0;
  core::FrontToBack acc;
  core::RayCounters counters;
  integrator.integrate(core::Ray{p, -glm::normalize(lightDirection)}, core::Interval{0.0, 4.0},
                       march, acc, counters);
  return 1.0 - acc.transparency();
}

TEST(ShadowField, SweepMatchesAShadowRayMarchFromEachVoxel) {
  struct Case {
    const char* json;
    DVec3 direction;
    double tolerance;
  };
  // Along a grid axis the sweep is the trapezoidal march itself; oblique directions add the
  // bilinear interpolation between slices (a blur of about a voxel).
  for (const Case& c : {Case{"[1, 0, 0]", DVec3(1, 0, 0), 2e-3}, Case{"[0, -1, 0]", DVec3(0, -1, 0), 2e-3},
                        Case{"[1, -0.5, -0.3]", DVec3(1, -0.5, -0.3), 3e-2}}) {
    SCOPED_TRACE(c.json);
    const Scene scene = parseScene(shadowScene(c.json), "shadow.json");
    double worst = 0.0, deepest = 0.0;
    for (double x = -0.6; x <= 0.6; x += 0.1)
      for (double y = -0.3; y <= 0.3; y += 0.15) {
        const DVec3 p(x, y, 0.05);  // voxel centres: multiples of 0.05
        const double s = shadowAt(scene, p);
        EXPECT_GE(s, 0.0);
        EXPECT_LE(s, 1.0);
        worst = std::max(worst, std::abs(s - marchedShadow(scene, p, c.direction)));
        deepest = std::max(deepest, s);
      }
    EXPECT_LT(worst, c.tolerance);
    EXPECT_GT(deepest, 0.5) << "the test must reach deep shadow";
  }
}

TEST(ShadowField, AccumulatesAlongTheLight) {
  const Scene scene = parseScene(shadowScene("[1, 0, 0]"), "shadow.json");
  double previous = 0.0;
  const double xMin = scene.volume->fields->worldBounds().lower.x;
  for (double x = -0.75; x <= 0.7; x += 0.05) {  // voxel centres through both blobs
    const double s = shadowAt(scene, DVec3(x, 0.0, 0.0));
    EXPECT_GE(s, previous) << x;
    previous = s;
  }
  EXPECT_EQ(shadowAt(scene, DVec3(std::ceil(xMin / 0.05) * 0.05, 0.0, 0.0)), 0.0)
      << "the first slice of the volume's box, upstream of every opacity";
  EXPECT_GT(previous, 0.5);                                 // behind both blobs
  EXPECT_EQ(scene.volume->fields->field(1).source.rfind("shadow:", 0), 0u);
  const std::vector<std::string> effects = effectsOf(scene).names();
  EXPECT_NE(std::find(effects.begin(), effects.end(), "decoderShadowField"), effects.end());
}

/// The decoder's c' = (1 - s) c is single scattering of an isotropic medium whose emission
/// is all light from one directional light: the lit kernel with shadow rays computes it too.
TEST(ShadowField, DecoderShadowMatchesIsotropicShadowRays) {
  const Scene decoder = parseScene(shadowScene("[1, -0.5, -0.3]"), "shadow.json");
  std::string lit = shadowScene(
      "[1, -0.5, -0.3]", R"(, "lighting": {"phase": "isotropic", "diffuse": 1, "emissive": 0, "specular": 0})");
  lit = replaced(lit, std::string(",\n        ") + kShadowSlot, "");  // no shadow slot: rays instead
  lit.insert(lit.rfind('}'), R"(, "shadows": {"method": "rays", "step": 0.25})");
  const Scene rays = parseScene(lit, "lit.json");
  const RenderResult a = Renderer(decoder).render(RenderOptions{1, 16, {}, 0.0});
  const RenderResult b = Renderer(rays).render(RenderOptions{1, 16, {}, 0.0});
  EXPECT_EQ(a.stats.shadowRays, 0u);
  EXPECT_GT(b.stats.shadowRays, 0u);
  double sq = 0.0, peak = 0.0;
  int n = 0;
  for (int y = 0; y < a.film.height(); ++y)
    for (int x = 0; x < a.film.width(); ++x) {
      const Vec4 p = a.film.rgba(x, y), q = b.film.rgba(x, y);
      for (int k = 0; k < 4; ++k) {
        sq += double(p[k] - q[k]) * double(p[k] - q[k]);
        ++n;
      }
      peak = std::max(peak, double(p.r));
    }
  EXPECT_GT(peak, 0.05);
  EXPECT_LT(std::sqrt(sq / n), 0.01);
}

TEST(ShadowField, BuiltOnceInDependencyOrderAtItsPlaceInTheFieldList) {
  // The field the shadow field accumulates comes after it in the list: the shadow field is
  // computed once from it (not from the field at its old index) and keeps its own place.
  const Scene plain = parseScene(shadowScene("[1, -0.5, -0.3]"), "shadow.json");
  const std::string tint = R"({"name": "tint", "procedural": {"type": "ramp", "name": "tint", "voxelSize": 0.05,
          "lower": [-1, -1, -1], "upper": [1, 1, 1], "origin": [-1, 0, 0], "length": 2}},
        {"name": "shadow", "shadow": {"light": 0}},
        {"name": "density")";
  std::string json = replaced(shadowScene("[1, -0.5, -0.3]"), R"(,
        {"name": "shadow", "shadow": {"light": 0}})", "");
  json = replaced(json, R"({"name": "density")", tint);
  const Scene moved = parseScene(json, "shadow_moved.json");
  const volume::Volume& fields = *moved.volume->fields;
  ASSERT_EQ(fields.fieldCount(), 3u);
  EXPECT_EQ(fields.field(0).name, "tint");
  EXPECT_EQ(fields.field(1).name, "shadow");
  EXPECT_EQ(fields.field(2).name, "density");
  EXPECT_EQ(moved.volume->classifier->slotField(0), 2);
  EXPECT_EQ(moved.volume->classifier->slotField(1), 1);
  EXPECT_EQ(fields.field(1).source, plain.volume->fields->field(1).source);
  EXPECT_EQ(fields.field(1).activeVoxels, plain.volume->fields->field(1).activeVoxels);
  EXPECT_EQ(fields.field(1).maxValue, plain.volume->fields->field(1).maxValue);
  for (double x = -0.75; x <= 0.7; x += 0.05)
    EXPECT_EQ(shadowAt(moved, DVec3(x, 0.02, 0.01)), shadowAt(plain, DVec3(x, 0.02, 0.01))) << x;
}

TEST(ShadowField, BadRequestsAreLoadErrors) {
  const auto error = [](const std::string& json) {
    try {
      parseScene(json, "bad.json");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string s = shadowScene("[1, 0, 0]");
  std::string noLight = s;
  noLight.replace(noLight.find(R"("light": 0)"), 10, R"("light": 3)");
  EXPECT_NE(error(noLight).find("/volume/fields/1/shadow/light: no light 3"), std::string::npos)
      << error(noLight);
  const std::string point = replaced(s, R"("type": "directional", "direction": [1, 0, 0])",
                                     R"("type": "point", "position": [2, 0, 0])");
  EXPECT_NE(error(point).find("needs a directional light"), std::string::npos) << error(point);
  std::string first = replaced(s, R"(,
        {"name": "shadow", "shadow": {"light": 0}})", "");
  first = replaced(first, R"({"name": "density")", R"({"name": "shadow", "shadow": {"light": 0}}, {"name": "density")");
  EXPECT_NE(error(first).find("cannot be the first field"), std::string::npos) << error(first);
  // Nothing but the shadow field in the decoder: no opacity to accumulate.
  std::string alone = s;
  const std::size_t l0 = alone.find(R"("L0")"), l1 = alone.find(R"("L1")");
  alone.erase(l0, l1 - l0);
  EXPECT_NE(error(alone).find("needs a decoder slot with another field"), std::string::npos)
      << error(alone);
  std::string typo = s;
  typo.replace(typo.find(R"("light": 0)"), 10, R"("light": 0, "lihgt": 1)");
  EXPECT_NE(error(typo).find("lihgt"), std::string::npos) << error(typo);
}

}  // namespace
}  // namespace mfrt::scenes
