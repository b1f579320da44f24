// Image-plane filter benchmark (issue 7): renders a scene through an orthographic copy of its
// camera with 1 ray, explicit 2x2 / 4x4 Gaussian, the tensor filter and the adaptive tensor
// filter, and compares each with a 16x16 explicit Gaussian reference (same sigma).
// Usage: mfrt_filter_bench scene.json [width height sigma maxCorrection threads]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/image_metrics.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

using namespace mfrt;

int main(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::fprintf(stderr, "usage: %s scene.json [width height sigma maxCorrection threads]\n", argv[0]);
      return 2;
    }
    const int width = argc > 2 ? std::atoi(argv[2]) : 96;
    const int height = argc > 3 ? std::atoi(argv[3]) : 72;
    const double sigma = argc > 4 ? std::atof(argv[4]) : 0.5;
    const double maxCorrection = argc > 5 ? std::atof(argv[5]) : 0.02;
    const int threads = argc > 6 ? std::atoi(argv[6]) : 1;
    scenes::Scene scene = scenes::loadScene(argv[1]);
    core::Camera::Desc d = scene.camera.desc();
    if (d.projection == core::Projection::Perspective) {
      // The same view orthographically: the frame the perspective camera sees at its focus.
      const double dist = glm::length(d.lookAt - d.position);
      const double frameHeight = 2.0 * dist * std::tan(0.5 * d.verticalFovDegrees * M_PI / 180.0);
      d.frameWidth = frameHeight * double(d.width) / d.height;
      d.projection = core::Projection::Orthographic;
    }
    d.width = width;
    d.height = height;
    scene.camera = core::Camera(d);
    struct Variant { const char* name; scenes::FilterSettings f; };
    using T = scenes::FilterSettings::Type;
    const Variant reference{"explicit 16x16", {T::Gaussian, 16, sigma, 0.0, 1.0}};
    const Variant variants[] = {
        {"1 ray", {T::Box, 1, sigma, 0.0, 0.0}},
        {"explicit 2x2", {T::Gaussian, 2, sigma, 0.0, 0.0}},
        {"explicit 4x4", {T::Gaussian, 4, sigma, 0.0, 0.0}},
        {"tensor", {T::Tensor, 4, sigma, 0.0, 1.0}},
        {"adaptive tensor", {T::Tensor, 4, sigma, 0.0, maxCorrection}},
    };
    scenes::RenderOptions options;
    options.threads = threads;
    const auto run = [&](const Variant& v) {
      scene.filter = v.f;
      scenes::Renderer renderer(scene);
      return renderer.render(options);
    };
    const scenes::RenderResult ref = run(reference);
    std::printf("| method | time (s) | rays/pixel | samples/pixel | RMSE RGBA | max RGBA | RMSE T | fallbacks |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    const double pixels = double(width) * height;
    std::printf("| %s (reference) | %.3f | %.1f | %.0f | 0 | 0 | 0 | - |\n", reference.name,
                ref.renderSeconds, ref.stats.rays / pixels, ref.stats.samples / pixels);
    for (const Variant& v : variants) {
      const scenes::RenderResult r = run(v);
      const core::ImageError e = core::compareFilms(r.film, ref.film);
      std::printf("| %s | %.3f | %.2f | %.0f | %.2e | %.2e | %.2e | %llu / %llu |\n", v.name,
                  r.renderSeconds, r.stats.rays / pixels, r.stats.samples / pixels, e.rmseRgba,
                  e.maxRgba, e.rmseT, (unsigned long long)r.stats.tensorFallbacks,
                  (unsigned long long)r.stats.tensorPixels);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
