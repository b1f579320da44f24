// Issue 9, "Around the suite": determinism across thread counts and the floating-point
// environment of render threads. Runs in CI with the other hard cases (label `hardcases`).
#include <gtest/gtest.h>

#include <atomic>

#include "core/parallel.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/hardcases/hardcase_util.h"

namespace mfrt {
namespace {

// An adaptive scene (subdivision on, blobs with sharp edges, a torus clipping the volume),
// so refinement counts and early termination differ pixel by pixel.
const char* kAdaptiveScene = R"({
  "camera": { "position": [0.3, 0.8, 3.2], "fovY": 40, "resolution": [72, 56] },
  "volume": { "procedural": { "type": "blobs", "voxelSize": 0.05, "blobs": [
      { "center": [-0.4, 0, 0], "radius": 0.5, "density": 1.5 },
      { "center": [0.5, 0.2, -0.2], "radius": 0.3, "density": 3 } ] },
    "transferFunction": { "range": [0, 1], "color": [[0, 0.2, 0.4, 1], [1, 1, 0.6, 0.2]],
                          "opacity": [[0, 0], [0.3, 0.05], [0.31, 0.8], [1, 0.9]] } },
  "meshes": [ { "procedural": { "type": "torus", "majorRadius": 0.8, "minorRadius": 0.1 },
                "transform": { "rotate": [60, 1, 0, 0] } } ],
  "integrator": { "step": 1.0, "maxSubdivisionDepth": 6, "transparencyThreshold": 0.02 },
  "filter": { "samples": 1 },
  "output": { "aovs": ["samples", "subdivisions"] } })";

TEST(Determinism, SameBitsAndSubdivisionsAtOneTwoAndEightThreads) {
  const scenes::Scene scene = scenes::parseScene(kAdaptiveScene, "adaptive.json");
  const scenes::Renderer renderer(scene);
  std::uint64_t hash = 0, subdivisions = 0, samples = 0;
  std::vector<float> aovs;
  for (int threads : {1, 2, 8}) {
    for (int tileSize : {16, 7}) {
      scenes::RenderOptions options;
      options.threads = threads;
      options.tileSize = tileSize;
      const scenes::RenderResult r = renderer.render(options);
      std::vector<float> a;
      for (int y = 0; y < 56; ++y)
        for (int x = 0; x < 72; ++x) a.push_back(r.film.subdivisions(x, y));
      if (hash == 0) {
        hash = hardcases::hashFilm(r.film);
        subdivisions = r.stats.subdivisions;
        samples = r.stats.samples;
        aovs = a;
        ASSERT_GT(subdivisions, 100u) << "the scene must exercise adaptive subdivision";
        continue;
      }
      EXPECT_EQ(hardcases::hashFilm(r.film), hash) << threads << " threads, tile " << tileSize;
      EXPECT_EQ(r.stats.subdivisions, subdivisions) << threads << " threads";
      EXPECT_EQ(r.stats.samples, samples) << threads << " threads";
      EXPECT_EQ(a, aovs) << "per-pixel subdivision counts, " << threads << " threads";
    }
  }
}

// FTZ/DAZ is set inside every tile, whatever the calling thread's mode and whichever TBB
// thread (or the caller itself, which TBB also uses) runs it.
TEST(FloatingPointEnvironment, FlushToZeroIsOnInsideEveryTile) {
  const bool before = core::flushDenormalsToZero();
  core::setFlushDenormalsToZero(false);
  for (int threads : {1, 2, 8}) {
    std::atomic<int> tiles{0}, withFtz{0}, flushed{0};
    core::parallelForTiles(200, 120, 8, threads, [&](const core::TileRect&) {
      ++tiles;
      withFtz += core::flushDenormalsToZero();
      volatile float tiny = 1e-39f;  // denormal: DAZ reads it as 0, FTZ flushes the product
      volatile float product = tiny * 0.5f;
      flushed += product == 0.0f;
    });
    EXPECT_EQ(tiles.load(), 25 * 15);
    EXPECT_EQ(withFtz.load(), tiles.load()) << threads << " threads";
    EXPECT_EQ(flushed.load(), tiles.load()) << threads << " threads";
    // ...and the caller's own mode is back afterwards (a host's or Python's thread must not
    // go on flushing denormals: 5e-324 read as 0 made Volume.from_numpy refuse it).
    EXPECT_FALSE(core::flushDenormalsToZero()) << threads << " threads";
    volatile double denormal = 5e-324;
    EXPECT_GT(denormal, 0.0) << threads << " threads";
  }
  core::setFlushDenormalsToZero(before);
}

}  // namespace
}  // namespace mfrt
