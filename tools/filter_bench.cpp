// Image-plane filter benchmark (issue 7): renders a scene with 1 ray, explicit 2x2 / 4x4
// Gaussian, the tensor filter, the adaptive tensor filter (maxCorrection) and the explicit
// 4x4 Gaussian under the neighbour rule (neighbourThreshold, one row per threshold), and
// compares each with a 16x16 explicit Gaussian reference (same sigma). By default through an
// orthographic copy of the scene's camera (the frame the perspective camera sees at its
// look-at distance); --perspective keeps the scene's camera.
// Usage: mfrt_filter_bench [--perspective] scene.json [width height sigma maxCorrection
//        threads neighbourThresholds]   (neighbourThresholds: comma-separated, e.g. 0.01,0.05)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "core/image_metrics.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

using namespace mfrt;

namespace {

std::vector<double> parseList(const char* s) {
  std::vector<double> out;
  while (*s) {
    char* end = nullptr;
    out.push_back(std::strtod(s, &end));
    if (end == s) break;
    s = *end == ',' ? end + 1 : end;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::vector<const char*> args;
    bool perspective = false;
    for (int i = 1; i < argc; ++i) {
      if (std::strcmp(argv[i], "--perspective") == 0) perspective = true;
      else args.push_back(argv[i]);
    }
    if (args.empty()) {
      std::fprintf(stderr,
                   "usage: %s [--perspective] scene.json [width height sigma maxCorrection threads "
                   "neighbourThresholds]\n",
                   argv[0]);
      return 2;
    }
    const auto arg = [&](std::size_t i) { return i < args.size() ? args[i] : nullptr; };
    const int width = arg(1) ? std::atoi(arg(1)) : 96;
    const int height = arg(2) ? std::atoi(arg(2)) : 72;
    const double sigma = arg(3) ? std::atof(arg(3)) : 0.5;
    const double maxCorrection = arg(4) ? std::atof(arg(4)) : 0.02;
    const int threads = arg(5) ? std::atoi(arg(5)) : 1;
    const std::vector<double> thresholds = parseList(arg(6) ? arg(6) : "0.01,0.05");
    scenes::Scene scene = scenes::loadScene(args[0]);
    core::Camera::Desc d = scene.camera.desc();
    if (d.projection == core::Projection::Perspective && !perspective) {
      // The same view orthographically: the frame the perspective camera sees at its focus.
      const double dist = glm::length(d.lookAt - d.position);
      const double frameHeight = 2.0 * dist * std::tan(0.5 * d.verticalFovDegrees * M_PI / 180.0);
      d.frameWidth = frameHeight * double(d.width) / d.height;
      d.projection = core::Projection::Orthographic;
    }
    d.width = width;
    d.height = height;
    scene.camera = core::Camera(d);
    std::printf("camera: %s, %dx%d, sigma %.3g px\n\n",
                d.projection == core::Projection::Perspective ? "perspective" : "orthographic",
                width, height, sigma);
    struct Variant { std::string name; scenes::FilterSettings f; };
    using T = scenes::FilterSettings::Type;
    const scenes::FilterSettings none{T::Box, 1, sigma, 0.0, 1.0, std::nullopt};
    const Variant reference{"explicit 16x16", {T::Gaussian, 16, sigma, 0.0, 1.0, std::nullopt}};
    std::vector<Variant> variants = {
        {"1 ray", none},
        {"explicit 2x2", {T::Gaussian, 2, sigma, 0.0, 1.0, std::nullopt}},
        {"explicit 4x4", {T::Gaussian, 4, sigma, 0.0, 1.0, std::nullopt}},
        {"tensor", {T::Tensor, 4, sigma, 0.0, 1.0, std::nullopt}},
        {"adaptive tensor", {T::Tensor, 4, sigma, 0.0, maxCorrection, std::nullopt}},
    };
    for (double eps : thresholds) {
      char name[64];
      std::snprintf(name, sizeof name, "neighbour 4x4, eps %g", eps);
      variants.push_back({name, {T::Gaussian, 4, sigma, 0.0, 1.0, eps}});
    }
    scenes::RenderOptions options;
    options.threads = threads;
    const auto run = [&](const Variant& v) {
      scene.filter = v.f;
      scenes::Renderer renderer(scene);
      return renderer.render(options);
    };
    const scenes::RenderResult ref = run(reference);
    std::printf("| method | time (s) | rays/pixel | samples/pixel | RMSE RGBA | max RGBA | RMSE T | "
                "fallbacks or refined |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    const double pixels = double(width) * height;
    std::printf("| %s (reference) | %.3f | %.1f | %.0f | 0 | 0 | 0 | - |\n", reference.name.c_str(),
                ref.renderSeconds, ref.stats.rays / pixels, ref.stats.samples / pixels);
    for (const Variant& v : variants) {
      const scenes::RenderResult r = run(v);
      const core::ImageError e = core::compareFilms(r.film, ref.film);
      char counts[64] = "-";
      if (r.stats.tensorPixels > 0)
        std::snprintf(counts, sizeof counts, "%llu / %llu", (unsigned long long)r.stats.tensorFallbacks,
                      (unsigned long long)r.stats.tensorPixels);
      else if (r.stats.adaptivePixels > 0)
        std::snprintf(counts, sizeof counts, "%llu / %llu", (unsigned long long)r.stats.refinedPixels,
                      (unsigned long long)r.stats.adaptivePixels);
      std::printf("| %s | %.3f | %.2f | %.0f | %.2e | %.2e | %.2e | %s |\n", v.name.c_str(),
                  r.renderSeconds, r.stats.rays / pixels, r.stats.samples / pixels, e.rmseRgba,
                  e.maxRgba, e.rmseT, counts);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
