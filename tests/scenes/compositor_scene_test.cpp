// The multi-resolution compositor through whole frames (issue: units that do not drift,
// adaptive supersampling, AOVs): scaling the scene with its opacity unit leaves the image
// unchanged; adaptive error against the eq. (18) reference falls as epsilon shrinks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/image_metrics.h"
#include "core/image_writer.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"
#include "tests/support/test_scenes.h"

namespace mfrt::scenes {
namespace {

/// Two blobs seen by a perspective camera; every length multiplied by `s`.
std::string blobScene(double s) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "camera": {"position": [0, 0.5, 3], "lookAt": [0, 0, 0], "resolution": [24, 18]},
    "volume": {"procedural": )" + testing::twoBlobsProcedural() + R"(,
               "transferFunction": {"range": [0, 1], "color": [[0, 0.2, 0.4, 1], [1, 1, 0.6, 0.2]],
                                    "opacity": [[0, 0], [1, 0.15]]}},
    "integrator": {"step": 0.5, "opacityUnit": 0.05, "terminationTransparency": 0}
  })");
  const auto scale3 = [s](nlohmann::json& v) { for (auto& x : v) x = x.get<double>() * s; };
  scale3(j["camera"]["position"]);
  j["volume"]["procedural"]["voxelSize"] = 0.05 * s;
  for (auto& b : j["volume"]["procedural"]["blobs"]) {
    scale3(b["center"]);
    b["radius"] = b["radius"].get<double>() * s;
  }
  j["integrator"]["opacityUnit"] = 0.05 * s;
  return j.dump();
}

TEST(CompositorScene, ScalingSceneAndOpacityUnitTogetherKeepsTheImage) {
  const Scene unit = parseScene(blobScene(1.0), "unit.json");
  const RenderResult reference = Renderer(unit).render(RenderOptions{1, 16, {}, 0.0});
  double coverage = 0.0;
  for (int y = 0; y < 18; ++y)
    for (int x = 0; x < 24; ++x) coverage += 1.0 - reference.film.transparency(x, y);
  ASSERT_GT(coverage, 20.0);  // the blobs are visible
  for (double s : {1e-3, 1e3}) {
    const Scene scaled = parseScene(blobScene(s), "scaled.json");
    const RenderResult r = Renderer(scaled).render(RenderOptions{1, 16, {}, 0.0});
    const core::ImageError e = core::compareFilms(r.film, reference.film);
    EXPECT_LT(e.maxRgba, 1e-5) << "scale " << s;
    EXPECT_LT(e.maxT, 1e-5) << "scale " << s;
  }
}

TEST(CompositorScene, ChangingTheStepBarelyChangesTheImage) {
  Scene coarse = parseScene(blobScene(1.0), "s.json");
  nlohmann::json fine = nlohmann::json::parse(blobScene(1.0));
  applySetting(fine, "integrator.step", 0.125);
  const RenderResult a = Renderer(coarse).render(RenderOptions{1, 16, {}, 0.0});
  const RenderResult b = Renderer(parseScene(fine.dump(), "f.json")).render(RenderOptions{1, 16, {}, 0.0});
  // Alpha correction: no drift of overall opacity with the step, only quadrature error.
  EXPECT_LT(core::compareFilms(a.film, b.film).maxRgba, 2e-3);
  EXPECT_GT(b.stats.samples, 3 * a.stats.samples);
}

/// An opaque-ish box seen edge-on: sharp transparency changes at its faces.
std::string sharpScene(double epsilon, int depth) {
  return R"({
    "camera": {"projection": "orthographic", "position": [0.03, 0.02, -3], "lookAt": [0.03, 0.02, 0],
               "frameWidth": 2.6, "resolution": [20, 20]},
    "volume": {"procedural": {"type": "box", "voxelSize": 0.1, "lower": [-0.55, -0.55, -0.55], "upper": [0.55, 0.55, 0.55]},
               "transferFunction": {"range": [0, 1], "color": [[0, 0, 0, 1], [1, 1, 0.5, 0]],
                                    "opacity": [[0, 0], [1, 0.9]]}},
    "integrator": {"step": 2.0, "terminationTransparency": 0, "transparencyThreshold": )" +
         std::to_string(epsilon) + R"(, "maxSubdivisionDepth": )" + std::to_string(depth) + R"(},
    "filter": {"samples": 1},
    "output": {"aovs": ["samples", "subdivisions"]}
  })";
}

TEST(CompositorScene, AdaptiveErrorFallsWithThresholdAndRespectsCaps) {
  const Scene base = parseScene(sharpScene(0.1, 0), "sharp.json");
  RenderOptions refOptions{1, 16, {}, 1e-7};
  const RenderResult reference = Renderer(base).render(refOptions);
  const double fixedError = core::compareFilms(Renderer(base).render(RenderOptions{1, 16, {}, 0.0}).film,
                                               reference.film).rmseRgba;
  double previous = fixedError;
  std::uint64_t previousSamples = 0;
  for (double eps : {0.2, 0.1, 0.05, 0.02}) {
    const RenderResult r = Renderer(parseScene(sharpScene(eps, 8), "sharp.json")).render(RenderOptions{1, 16, {}, 0.0});
    const double error = core::compareFilms(r.film, reference.film).rmseRgba;
    EXPECT_LE(error, previous * 1.0001) << "eps " << eps;
    EXPECT_GT(r.stats.subdivisions, 0u);
    EXPECT_GE(r.stats.samples, previousSamples);
    EXPECT_EQ(r.stats.sampleCapHits, 0u);
    previous = error;
    previousSamples = r.stats.samples;
    // AOVs carry the per-ray counts.
    double aovSamples = 0.0;
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 20; ++x) aovSamples += r.film.samples(x, y);
    EXPECT_DOUBLE_EQ(aovSamples, double(r.stats.samples));
  }
  EXPECT_LT(previous, 0.5 * fixedError);
  // epsilon = 0 with a deep cap converges to the reference.
  const RenderResult deep = Renderer(parseScene(sharpScene(0.0, 10), "sharp.json")).render(RenderOptions{1, 16, {}, 0.0});
  EXPECT_LT(core::compareFilms(deep.film, reference.film).rmseRgba, 1e-3);
}

TEST(CompositorScene, ExrCarriesAovChannelsAndTransparency) {
  const Scene scene = parseScene(sharpScene(0.05, 4), "sharp.json");
  const RenderResult r = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
  const std::string path = (std::filesystem::temp_directory_path() / "mfrt-aov-test.exr").string();
  core::writeImage(r.film, path, Vec3(0.0f), {{"test", "1"}});
  const core::ImageData image = core::readImage(path);
  std::filesystem::remove(path);
  const std::vector<std::string> expected{"R", "G", "B", "A", "T", "samples", "subdivisions"};
  EXPECT_EQ(image.channels, expected);
  EXPECT_FLOAT_EQ(image.pixels[4], r.film.transparency(0, 0));
  EXPECT_FLOAT_EQ(image.pixels[5], r.film.samples(0, 0));
}

TEST(CompositorScene, EveryOutputFormatReadsBackWithWhatItCanHold) {
  // Soft blobs: many partly transparent pixels, where straight and premultiplied colour differ.
  const Scene scene = parseScene(blobScene(1.0), "blobs.json");
  const RenderResult r = Renderer(scene).render(RenderOptions{1, 16, {}, 0.0});
  const core::Film& film = r.film;
  const Vec3 background(0.1f, 0.2f, 0.3f);
  const auto over = [&](std::size_t i, int k) {
    const int x = int(i % std::size_t(film.width())), y = int(i / std::size_t(film.width()));
    return double(film.rgba(x, y)[k]) + double(film.transparency(x, y)) * background[k];
  };
  const auto srgb = [](double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  };
  const std::size_t n = std::size_t(film.width()) * film.height();
  // How a format stores the film: float premultiplied RGBA, 8-bit sRGB with straight alpha
  // (colour C / A, A linear), or RGB over the background (sRGB-encoded when 8-bit).
  enum class Stored { Premultiplied, Straight, OverBackground };
  struct Case {
    const char* extension;
    core::DisplayAlpha alpha;
    Stored stored;
    std::size_t channels;
    double tolerance;  // per channel, in the format's own encoding
    bool display;      // sRGB 8-bit, else linear float
  };
  // Float TIFF is exact; RGBE (hdr) keeps 8 mantissa bits under one exponent per pixel;
  // 8-bit formats round to 1/255; JPEG is lossy on top (mean error of a few levels).
  constexpr double k8Bit = 0.5 / 255 + 1e-6;
  const core::DisplayAlpha straight = core::DisplayAlpha::Straight, overBackground = core::DisplayAlpha::OverBackground;
  const Case cases[] = {
      {".tif", straight, Stored::Premultiplied, 4, 0.0, false},
      {".png", straight, Stored::Straight, 4, k8Bit, true},
      {".tga", straight, Stored::Straight, 4, k8Bit, true},
      {".png", overBackground, Stored::OverBackground, 3, k8Bit, true},
      {".tga", overBackground, Stored::OverBackground, 3, k8Bit, true},
      {".hdr", straight, Stored::OverBackground, 3, 1.0 / 128, false},
      {".bmp", straight, Stored::OverBackground, 3, k8Bit, true},
      {".jpg", straight, Stored::OverBackground, 3, 6.0 / 255, true},
  };
  double partialPixels = 0;  // 0 < A < 1: where straight and premultiplied colour differ
  for (std::size_t i = 0; i < n; ++i) {
    const float a = film.rgba(int(i % std::size_t(film.width())), int(i / std::size_t(film.width()))).a;
    partialPixels += a > 0.02f && a < 0.98f;
  }
  ASSERT_GE(partialPixels, 10);
  for (const Case& c : cases) {
    const std::string path =
        (std::filesystem::temp_directory_path() / (std::string("mfrt-format-test") + c.extension)).string();
    core::writeImage(film, path, background, {{"test", "1"}}, c.alpha);
    const core::ImageData image = core::readImage(path);
    std::filesystem::remove(path);
    const std::string label = std::string(c.extension) + (c.alpha == overBackground ? " over the background" : "");
    ASSERT_EQ(image.width, film.width()) << label;
    ASSERT_EQ(image.height, film.height()) << label;
    ASSERT_EQ(image.channels.size(), c.channels) << label;
    const std::size_t nc = c.channels;
    const bool rgbe = c.extension == std::string(".hdr"), jpeg = c.extension == std::string(".jpg");
    double worst = 0.0, sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const int x = int(i % std::size_t(film.width())), y = int(i / std::size_t(film.width()));
      const Vec4& rgba = film.rgba(x, y);
      // RGBE shares one exponent per pixel: its error is relative to the pixel's largest channel.
      const double scale = rgbe ? std::max({over(i, 0), over(i, 1), over(i, 2), 1e-3}) : 1.0;
      for (std::size_t k = 0; k < nc; ++k) {
        double expected;
        if (c.stored == Stored::Premultiplied) {
          expected = rgba[int(k)];
        } else if (c.stored == Stored::Straight) {
          const double a = std::clamp(double(rgba.a), 0.0, 1.0);
          expected = k == 3 ? a : a > 0.0 ? srgb(double(rgba[int(k)]) / a) : 0.0;
        } else {
          expected = c.display ? srgb(over(i, int(k))) : over(i, int(k));
        }
        const double error = std::abs(image.pixels[i * nc + k] - expected) / scale;
        worst = std::max(worst, error);
        sum += error;
      }
    }
    // JPEG rings at the test image's sharp edges: bound its mean, every other format's maximum.
    EXPECT_LE(jpeg ? sum / double(n * nc) : worst, c.tolerance) << label;
  }
}

TEST(CompositorScene, EarlyTerminationIsCountedAndBounded) {
  nlohmann::json j = nlohmann::json::parse(sharpScene(0.1, 0));
  applySetting(j, "integrator.terminationTransparency", 0.01);
  applySetting(j, "integrator.step", 0.25);
  const RenderResult cut = Renderer(parseScene(j.dump(), "cut.json")).render(RenderOptions{1, 16, {}, 0.0});
  applySetting(j, "integrator.terminationTransparency", 0.0);
  const RenderResult full = Renderer(parseScene(j.dump(), "full.json")).render(RenderOptions{1, 16, {}, 0.0});
  EXPECT_GT(cut.stats.earlyTerminations, 0u);
  EXPECT_EQ(full.stats.earlyTerminations, 0u);
  EXPECT_LT(cut.stats.samples, full.stats.samples);
  EXPECT_LE(core::compareFilms(cut.film, full.film).maxRgba, 0.01 + 1e-6);  // at most T_cut * colour
}

}  // namespace
}  // namespace mfrt::scenes
