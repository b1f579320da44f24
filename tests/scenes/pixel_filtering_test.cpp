// The scene's image-plane filter through the renderer: the trivial filter is the plain
// centre ray bit for bit, explicit and tensor filters give finite images in range, the tensor
// filter (orthographic and perspective) is counted and falls back on surfaces, the neighbour
// rule refines exactly the pixels that differ from a neighbour, independently of tiling and
// threads, and bad `filter` objects are load errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/image_metrics.h"
#include "scenes/mfrt.h"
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
  j["filter"] = {{"samples", 1}};  // "plain": one centre ray per pixel, explicitly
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

/// The tensor filter (sigma 0.5 px) and the single ray of scene `j`, each against explicit
/// 12x12 Gaussian supersampling: their RMSEs, printed under `label`, and the tensor frame.
struct TensorVsOneRay {
  RenderResult tensor;
  double eTensor, eOne;
};
TensorVsOneRay tensorVsOneRay(nlohmann::json j, const char* label) {
  j["filter"] = {{"type", "gaussian"}, {"samples", 12}, {"sigma", 0.5}};
  const RenderResult ref = renderJson(j);
  j["filter"] = {{"type", "tensor"}, {"samples", 4}, {"sigma", 0.5}};
  RenderResult tensor = renderJson(j);
  j.erase("filter");
  const RenderResult one = renderJson(j);
  expectInRange(tensor.film);
  EXPECT_EQ(tensor.stats.tensorPixels, 24u * 18u);
  const double eTensor = core::compareFilms(tensor.film, ref.film).rmseRgba;
  const double eOne = core::compareFilms(one.film, ref.film).rmseRgba;
  std::printf("%sRMSE vs explicit 12x12 Gaussian: one ray %.3e, tensor %.3e, fallbacks %llu\n",
              label, eOne, eTensor, (unsigned long long)tensor.stats.tensorFallbacks);
  return {std::move(tensor), eTensor, eOne};
}

TEST(PixelFiltering, TensorFilterIsCloserToSupersamplingThanOneRay) {
  const TensorVsOneRay r = tensorVsOneRay(smallOrtho(false), "");
  EXPECT_LT(r.eTensor, r.eOne);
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
  // The neighbour rule: explicit kernels only, a number >= 0, more than one ray to refine with.
  const auto message = [&](const nlohmann::json& filter) {
    nlohmann::json k = smallOrtho(false);
    k["filter"] = filter;
    try {
      parseScene(k.dump(), kDefault);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"type", "tensor"}, {"samples", 4}, {"neighbourThreshold", 0.1}})
                .find("default.json: /filter/neighbourThreshold: applies to the explicit kernels"),
            std::string::npos);
  EXPECT_NE(message({{"type", "gaussian"}, {"samples", 4}, {"neighbourThreshold", -0.1}})
                .find("/filter/neighbourThreshold: expected a number >= 0"),
            std::string::npos);
  EXPECT_NE(message({{"type", "gaussian"}, {"neighbourThreshold", 0.1}})
                .find("/filter/samples: expected samples >= 2 with 'neighbourThreshold'"),
            std::string::npos);
  EXPECT_NE(message({{"type", "box"}, {"samples", 2}, {"neighbourThreshold", "high"}})
                .find("/filter/neighbourThreshold"),
            std::string::npos);
  EXPECT_EQ(message({{"type", "tent"}, {"samples", 2}, {"neighbourThreshold", 0}}), "no error");
  // A perspective camera takes the tensor filter (it was orthographic only).
  nlohmann::json p = readSceneJson(kDefault);
  p["filter"] = {{"type", "tensor"}};
  EXPECT_NO_THROW(parseScene(p.dump(), kDefault));
  // Without `filter` a scene file is anti-aliased: box, 3 x 3 rays by the neighbour rule at 0.05;
  // a `filter` object starts from one ray per pixel.
  p.erase("filter");
  const FilterSettings d = parseScene(p.dump(), kDefault).filter;
  EXPECT_EQ(d.type, FilterSettings::Type::Box);
  EXPECT_EQ(d.samples, 3);
  EXPECT_EQ(d.neighbourThreshold, std::optional<double>(0.05));
  p["filter"] = nlohmann::json::object();
  EXPECT_EQ(parseScene(p.dump(), kDefault).filter.samples, 1);
  EXPECT_FALSE(parseScene(p.dump(), kDefault).filter.neighbourThreshold);
}

/// default.json at 24x18, perspective as written, with or without its torus.
nlohmann::json smallPerspective(bool meshes) {
  nlohmann::json j = readSceneJson(kDefault);
  j["camera"]["resolution"] = nlohmann::json::array({24, 18});
  if (!meshes) j.erase("meshes");
  j["filter"] = {{"samples", 1}};  // one centre ray per pixel, explicitly
  return j;
}

TEST(PixelFiltering, PerspectiveTensorIsCloserToSupersamplingThanOneRay) {
  const TensorVsOneRay r = tensorVsOneRay(smallPerspective(false), "perspective, ");
  EXPECT_LT(r.tensor.stats.tensorFallbacks, r.tensor.stats.tensorPixels / 4);
  EXPECT_LT(r.eTensor, 0.8 * r.eOne);
}

TEST(PixelFiltering, TensorWithSigmaZeroIsThePlainRay) {
  // Built in code (a scene file cannot say sigma = 0): the bundle is the ray itself.
  for (const nlohmann::json& j : {smallPerspective(true), smallOrtho(true)}) {
    Scene scene = parseScene(j.dump(), kDefault);
    const RenderResult plain = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
    scene.filter.type = FilterSettings::Type::Tensor;
    scene.filter.sigma = 0.0;
    const RenderResult tensor = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
    const core::ImageError e = core::compareFilms(tensor.film, plain.film);
    EXPECT_EQ(e.maxRgba, 0.0);
    EXPECT_EQ(e.maxT, 0.0);
    EXPECT_EQ(tensor.stats.rays, plain.stats.rays);
  }
}

RenderResult renderScene(const Scene& scene, int threads, int tileSize) {
  return Renderer(scene).render(RenderOptions{threads, tileSize, {}, 0.0});
}

bool samePixel(const core::Film& a, int ax, int ay, const core::Film& b, int bx, int by) {
  return a.rgba(ax, ay) == b.rgba(bx, by) && a.transparency(ax, ay) == b.transparency(bx, by);
}

/// An orthographic view straight down a constant box of fog: T is the same for every ray
/// through the box (the same path length, the same samples) and 1 beside it, so the image's
/// only feature is the box's sharp outline (a one-voxel trilinear ramp, under a pixel).
nlohmann::json boxEdgeScene() {
  return nlohmann::json::parse(R"({
    "camera": {"projection": "orthographic", "position": [0, 0, 3], "lookAt": [0, 0, 0],
               "up": [0, 1, 0], "frameWidth": 2.0, "resolution": [24, 18]},
    "volume": {
      "procedural": {"type": "box", "voxelSize": 0.02, "lower": [-0.47, -0.41, -0.5],
                     "upper": [0.53, 0.43, 0.5], "value": 1.0},
      "transferFunction": {"range": [0.0, 1.0], "color": [[0.0, 0.9, 0.6, 0.2], [1.0, 0.9, 0.6, 0.2]],
                           "opacity": [[0.0, 0.0], [1.0, 0.05]]}
    },
    "integrator": {"step": 0.5}
  })");
}

TEST(PixelFiltering, NeighbourRuleRefinesOnlyAlongASharpEdge) {
  const nlohmann::json j = boxEdgeScene();
  const Scene one = parseScene(j.dump(), kDefault);
  Scene full = one, adaptive = one;
  full.filter = FilterSettings{FilterSettings::Type::Gaussian, 4, 0.5, 0.0, 1.0, std::nullopt};
  adaptive.filter = full.filter;
  adaptive.filter.neighbourThreshold = 0.05;
  const RenderResult r1 = renderScene(one, 1, 16), rf = renderScene(full, 1, 16),
                     ra = renderScene(adaptive, 1, 16);
  const core::Film& f1 = r1.film;
  const int w = f1.width(), h = f1.height();
  const double pixel = 2.0 / w, voxel = 0.02;
  const DVec3 lo(-0.47, -0.41, 0.0), hi(0.53, 0.43, 0.0);
  int refined = 0, straddling = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // Distance of the pixel centre from the box's outline (world units).
      const DVec3 p = one.camera.generateRay(x + 0.5, y + 0.5).origin;
      const bool inside = p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y;
      const double dx = std::max({lo.x - p.x, p.x - hi.x, 0.0}), dy = std::max({lo.y - p.y, p.y - hi.y, 0.0});
      const double dist = inside ? std::min({p.x - lo.x, hi.x - p.x, p.y - lo.y, hi.y - p.y})
                                 : std::hypot(dx, dy);
      // Refined pixels are the explicit filter's, the others the centre ray's, bit for bit
      // (the explicit filter differs from the centre ray everywhere near the outline).
      const bool isRefined = samePixel(ra.film, x, y, rf.film, x, y) && !samePixel(rf.film, x, y, f1, x, y);
      if (!isRefined) {
        EXPECT_TRUE(samePixel(ra.film, x, y, f1, x, y)) << x << "," << y;
      } else {
        ++refined;
        EXPECT_LT(dist, pixel + voxel) << x << "," << y;  // on the edge: a neighbour across it
      }
      // A pixel whose 4-neighbour lies clearly on the other side of the outline is refined.
      if (dist > voxel)
        for (const auto& n : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const int nx = x + n.first, ny = y + n.second;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const DVec3 q = one.camera.generateRay(nx + 0.5, ny + 0.5).origin;
          const bool qInside = q.x > lo.x + voxel && q.x < hi.x - voxel && q.y > lo.y + voxel && q.y < hi.y - voxel;
          const bool qOutside = q.x < lo.x - voxel || q.x > hi.x + voxel || q.y < lo.y - voxel || q.y > hi.y + voxel;
          if (inside ? qOutside : qInside) {
            ++straddling;
            EXPECT_TRUE(isRefined) << x << "," << y;
            break;
          }
        }
    }
  EXPECT_GT(straddling, 30);
  EXPECT_EQ(std::uint64_t(refined), ra.stats.refinedPixels);
  EXPECT_EQ(ra.stats.adaptivePixels, std::uint64_t(w * h));
  EXPECT_LT(refined, w * h / 3);  // the outline, not the box
  // Rays: every centre ray (tiles' borders counted again) plus 16 per refined pixel.
  EXPECT_GE(ra.stats.rays, std::uint64_t(w * h + 16 * refined));
  EXPECT_LT(ra.stats.rays, rf.stats.rays / 2);
  std::printf("box outline: %d of %d pixels refined (%d clearly across the outline), %llu rays "
              "(explicit 4x4: %llu)\n",
              refined, w * h, straddling, (unsigned long long)ra.stats.rays,
              (unsigned long long)rf.stats.rays);
}

TEST(PixelFiltering, NeighbourRuleLimitsAreOneRayAndExplicit) {
  const Scene base = parseScene(smallPerspective(true).dump(), kDefault);  // volume and torus
  Scene one = base, full = base, none = base, all = base;
  full.filter = FilterSettings{FilterSettings::Type::Gaussian, 3, 0.5, 0.0, 1.0, std::nullopt};
  none.filter = full.filter;
  none.filter.neighbourThreshold = 1e30;
  all.filter = full.filter;
  all.filter.neighbourThreshold = 0.0;
  const RenderResult r1 = renderScene(one, 1, 16), rf = renderScene(full, 1, 16),
                     rn = renderScene(none, 1, 16), rall = renderScene(all, 1, 16);
  const std::uint64_t pixels = 24u * 18u;
  const core::ImageError eNone = core::compareFilms(rn.film, r1.film);
  EXPECT_EQ(eNone.maxRgba, 0.0);
  EXPECT_EQ(eNone.maxT, 0.0);
  EXPECT_EQ(rn.stats.refinedPixels, 0u);
  EXPECT_EQ(rn.stats.adaptivePixels, pixels);
  const core::ImageError eAll = core::compareFilms(rall.film, rf.film);
  EXPECT_EQ(eAll.maxRgba, 0.0);
  EXPECT_EQ(eAll.maxT, 0.0);
  EXPECT_EQ(rall.stats.refinedPixels, pixels);
  EXPECT_GT(core::compareFilms(rf.film, r1.film).maxRgba, 0.0);  // the two limits differ
  // The counters reach the JSON writers under their names.
  EXPECT_EQ(statsToJson(rall.stats)["refinedPixels"], pixels);
  EXPECT_EQ(statsToJson(rall.stats)["adaptivePixels"], pixels);
}

TEST(PixelFiltering, NeighbourRuleIsIndependentOfThreadsAndTiles) {
  Scene scene = parseScene(smallPerspective(true).dump(), kDefault);
  scene.filter = FilterSettings{FilterSettings::Type::Gaussian, 3, 0.5, 0.0, 1.0, 0.02};
  const RenderResult ref = renderScene(scene, 1, 16);
  EXPECT_GT(ref.stats.refinedPixels, 0u);
  EXPECT_LT(ref.stats.refinedPixels, ref.stats.adaptivePixels);
  for (const auto& [threads, tile] : {std::pair{2, 16}, std::pair{1, 5}, std::pair{2, 7}, std::pair{2, 1}}) {
    const RenderResult r = renderScene(scene, threads, tile);
    const core::ImageError e = core::compareFilms(r.film, ref.film);
    EXPECT_EQ(e.maxRgba, 0.0) << threads << " threads, tile " << tile;
    EXPECT_EQ(e.maxT, 0.0) << threads << " threads, tile " << tile;
    EXPECT_EQ(r.stats.refinedPixels, ref.stats.refinedPixels);
  }
  // A sub-rectangle sees the neighbours outside it: its pixels are the full frame's.
  const core::TileRect rect{5, 3, 17, 11};
  const RenderResult part = Renderer(scene).renderTile(rect, RenderOptions{2, 4, {}, 0.0});
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x)
      EXPECT_TRUE(samePixel(part.film, x - rect.x0, y - rect.y0, ref.film, x, y)) << x << "," << y;
}

}  // namespace
}  // namespace mfrt::scenes
