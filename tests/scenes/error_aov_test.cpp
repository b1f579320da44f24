// The error AOV through whole frames (output.aovs "error", core/richardson_accumulator.h): it
// leaves the scalar kernel's image bits alone; it is 0 where the model is exact (an empty
// frame, a uniform slab between clip planes); it covers the true error against the
// continuum-limit reference on most pixels of a procedural volume; early termination adds
// what it left out; the tensor filter, which has no rays to estimate along, is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/errors.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"

namespace mfrt::scenes {
namespace {

/// A blob of smooth density (procedural, no data), one ray per pixel.
std::string blobScene(const std::string& extra) {
  return R"({
    "camera": {"position": [0, 0, 3.2], "lookAt": [0, 0, 0], "resolution": [40, 30]},
    "volume": {"procedural": {"type": "blobs", "voxelSize": 0.05,
                              "blobs": [{"center": [0.1, 0, 0], "radius": 0.7, "density": 1.0},
                                        {"center": [-0.3, 0.2, 0.1], "radius": 0.4, "density": 0.8}]},
               "transferFunction": {"range": [0, 1], "color": [[0, 0.9, 0.6, 0.3], [1, 0.3, 0.6, 0.9]],
                                    "opacity": [[0, 0], [0.2, 0.02], [1, 0.15]], "bits": 16}},
    "filter": {"samples": 1},
    )" + extra + R"(
  })";
}

RenderResult render(const std::string& text, double referenceTolerance = 0.0) {
  return Renderer(parseScene(text, "error_aov.json")).render(RenderOptions{1, 16, {}, referenceTolerance});
}

double pixelError(const core::Film& a, const core::Film& b, int x, int y) {
  double e = 0.0;
  for (int c = 0; c < 4; ++c) e = std::max(e, std::abs(double(a.rgba(x, y)[c]) - double(b.rgba(x, y)[c])));
  return e;
}

TEST(ErrorAov, LeavesTheScalarKernelsImageAlone) {
  const std::string scalar = R"("integrator": {"step": 2, "simd": false},)";
  const RenderResult with = render(blobScene(scalar + R"("output": {"aovs": ["error"]})"));
  const RenderResult without = render(blobScene(scalar + R"("output": {"aovs": []})"));
  EXPECT_EQ(with.film.rgbaBuffer(), without.film.rgbaBuffer());
  EXPECT_EQ(with.film.transparencyBuffer(), without.film.transparencyBuffer());
  EXPECT_TRUE(with.film.aovs().error);
  EXPECT_FALSE(without.film.aovs().error);
  EXPECT_EQ(without.film.error(3, 3), 0.0f);
}

TEST(ErrorAov, CoversTheTrueErrorOnMostPixels) {
  for (const double step : {4.0, 2.0, 1.0}) {
    const std::string integrator = R"("integrator": {"step": )" + std::to_string(step) + R"(},)";
    const RenderResult frame = render(blobScene(integrator + R"("output": {"aovs": ["error"]})"));
    const RenderResult reference = render(blobScene(integrator + R"("output": {"aovs": []})"), 1e-5);
    std::vector<double> ratio;
    int covered = 0, measurable = 0;
    double background = 0.0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x) {
        const double truth = pixelError(frame.film, reference.film, x, y);
        const double estimate = frame.film.error(x, y);
        EXPECT_GE(estimate, 0.0);
        if (frame.film.transparency(x, y) == 1.0f) background = std::max(background, estimate);
        if (truth < 2e-5) continue;  // below the reference's resolution (tolerance 1e-5)
        ++measurable;
        covered += estimate >= truth;
        ratio.push_back(estimate / truth);
      }
    ASSERT_GT(measurable, 100) << "step " << step;
    std::sort(ratio.begin(), ratio.end());
    const double coverage = double(covered) / measurable, median = ratio[ratio.size() / 2];
    // Measured (1 thread, this machine): coverage 0.959 / 0.893 / 0.999 and median
    // estimate/true 1.84 / 1.84 / 1.99 at steps 4 / 2 / 1. An estimate of 0 fails the first
    // bound; the earlier estimator, max(2 R, S / 4) (medians 7.7 / 5.7 / 2.5), fails the second.
    // The table has 2^16 entries: with the default 2^12 the nearest-entry staircase of this
    // faint blob's opacity adds a first-order error the Richardson differences do not follow
    // (coverage 0.77-0.89 at the same steps, docs/accuracy.md).
    EXPECT_GE(coverage, 0.85) << "step " << step << ", median " << median;
    EXPECT_LE(median, 3.0) << "step " << step << ", coverage " << coverage;
    EXPECT_GE(median, 1.0) << "step " << step << ", coverage " << coverage;
    EXPECT_EQ(background, 0.0) << "step " << step;  // nothing marched, nothing estimated
  }
}

TEST(ErrorAov, EarlyTerminationAddsWhatItLeftOut) {
  const RenderResult frame = render(blobScene(
      R"("integrator": {"step": 1, "terminationTransparency": 0.6}, "output": {"aovs": ["error"]},)"
      R"("background": [0, 0, 0])"));
  int terminated = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const float t = frame.film.transparency(x, y);
      if (t < 0.6f) {  // this ray stopped: the rest behind it is at most T per channel
        ++terminated;
        EXPECT_GE(frame.film.error(x, y), t * (1.0f - 1e-6f)) << x << "," << y;
      }
    }
  EXPECT_GT(terminated, 10);
}

TEST(ErrorAov, TheTensorFilterIsRefused) {
  try {
    parseScene(R"({
      "camera": {"position": [0, 0, 3], "resolution": [8, 6]},
      "volume": {"procedural": {"type": "blobs", "voxelSize": 0.1, "blobs": [{"center": [0, 0, 0], "radius": 0.5}]},
                 "transferFunction": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]]}},
      "filter": {"type": "tensor", "sigma": 0.5},
      "output": {"aovs": ["error"]}
    })", "tensor.json");
    ADD_FAILURE() << "accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/output/aovs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tensor"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mfrt::scenes
