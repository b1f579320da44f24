// The error-controlled adaptive rule through the whole renderer, on scenes/thin_shell.json (a
// thin opaque shell in nearly empty space, procedural): it finds the shell that a coarse fixed
// step jumps over, beats a fixed step at fewer samples per ray, and stays bit-identical across
// threads and tiles.
#include <gtest/gtest.h>

#include <cmath>

#include "core/image_metrics.h"
#include "scenes/frame_setup.h"
#include "scenes/mfrt.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "volume/block_ranges.h"
#include "volume/extinction_bounds.h"
#include "volume/volume.h"
#include "volume/volume_integrator.h"
#include "tests/support/films.h"

namespace mfrt {
namespace {

SceneDocument shellAt(const char* step, const char* extra = nullptr) {
  SceneDocument doc = SceneDocument::load(MFRT_SOURCE_DIR "/scenes/thin_shell.json");
  doc.set("camera.resolution", {48, 36});
  doc.set("filter.samples", 1);
  doc.setText("integrator.step", step);
  if (extra) {
    doc.set("integrator.adaptive", "errorEstimate");
    doc.set("integrator.maxSubdivisionDepth", 6);
    doc.setText("integrator.errorTolerance", extra);
  }
  return doc;
}

double rmse(const core::Film& a, const core::Film& b) { return core::compareFilms(a, b).rmseRgba; }

TEST(ErrorControlledRender, BeatsAFixedStepAtFewerSamplesOnAThinShell) {
  const RenderOptions options{2, 8, {}, 0.0};
  // Near-continuum reference: a fixed step of 1/16 voxel.
  const RenderResult reference = SceneRenderer::fromDocument(shellAt("0.0625")).render(options);
  const RenderResult fixed = SceneRenderer::fromDocument(shellAt("0.5")).render(options);
  const RenderResult adaptive = SceneRenderer::fromDocument(shellAt("8", "0.3")).render(options);
  const RenderResult blind = [&] {
    SceneDocument doc = shellAt("8", "0.3");
    doc.set("integrator.featureVoxels", 0);
    return SceneRenderer::fromDocument(doc).render(options);
  }();
  const double fixedError = rmse(fixed.film, reference.film);
  const double adaptiveError = rmse(adaptive.film, reference.film);
  const double blindError = rmse(blind.film, reference.film);
  EXPECT_LT(adaptive.stats.samples, fixed.stats.samples);
  EXPECT_LT(adaptiveError, fixedError) << adaptiveError << " vs fixed " << fixedError;
  // Without the thin-feature check the estimate alone cannot see the shell between samples.
  EXPECT_GT(blindError, 2.0 * adaptiveError) << blindError;
}

TEST(ErrorControlledRender, ThreadsAndTilesAreBitIdentical) {
  const SceneRenderer r = SceneRenderer::fromDocument(shellAt("8", "0.1"));
  const RenderResult one = r.render(RenderOptions{1, 64, {}, 0.0});
  const RenderResult two = r.render(RenderOptions{2, 5, {}, 0.0});
  EXPECT_GT(one.stats.subdivisions, 0u);
  testing::expectSameFilm(one.film, two.film);
}

TEST(ErrorControlledRender, MemoryEstimateHoldsTheExtinctionBoundsExactly) {
  // Issue 19: the per-block extinction bounds (up to 64 MiB) were missing from the memory
  // estimate. They follow from the block ranges alone: the estimate is the bytes allocated.
  const SceneRenderer fixed = SceneRenderer::fromDocument(shellAt("0.5"));
  const SceneRenderer adaptive = SceneRenderer::fromDocument(shellAt("8", "0.3"));
  const scenes::FrameSetup& frame = adaptive.renderer().frame();
  ASSERT_TRUE(frame.extinctionBounds);
  const double bytes = double(frame.extinctionBounds->bytes());
  EXPECT_GT(bytes, 0.0);
  // The procedural shell has bricks on one lattice: sub-block bounds too, 9 floats per block.
  ASSERT_TRUE(frame.extinctionBounds->hasSubBlocks());
  const volume::Volume& volume = *adaptive.scene().volume->fields;
  ASSERT_TRUE(volume::ExtinctionBounds::subBlocksPossible(volume, *adaptive.scene().volume->classifier));
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(*adaptive.scene().volume->blockRanges, true), bytes);
  EXPECT_EQ(9.0 * volume::ExtinctionBounds::estimateBytes(*adaptive.scene().volume->blockRanges), bytes);
  EXPECT_EQ(scenes::estimateRenderMemory(adaptive.scene()) - scenes::estimateRenderMemory(fixed.scene()), bytes);
  EXPECT_FALSE(fixed.renderer().frame().extinctionBounds);
}

TEST(ExtinctionBounds, SubBlockBoundsHoldEverySampleAndAreTighterThanBlocks) {
  // Random points of the thin shell's box: each sample's extinction is within the bound of
  // its cell, from the 4^3 sub-blocks, and those never exceed their 8^3 block's bound, which
  // they undercut for many cells (the shell crosses a sub-block where it crosses a block).
  const SceneRenderer adaptive = SceneRenderer::fromDocument(shellAt("8", "0.3"));
  const scenes::FrameSetup& frame = adaptive.renderer().frame();
  ASSERT_TRUE(frame.extinctionBounds && frame.extinctionBounds->hasSubBlocks());
  volume::ExtinctionBounds blocksOnly = *volume::ExtinctionBounds::build(
      *adaptive.scene().volume->blockRanges, *adaptive.scene().volume->classifier, frame.model);
  ASSERT_FALSE(blocksOnly.hasSubBlocks());
  const auto integrator = frame.makeIntegrator();
  const Box3 box = adaptive.scene().volume->fields->worldBounds();
  const DMat4 worldToIndex = glm::inverse(adaptive.scene().volume->blockRanges->indexToWorld);
  std::uint64_t state = 12345;
  const auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1p-53;
  };
  int tighter = 0, nonzero = 0;
  for (int i = 0; i < 200000; ++i) {
    const DVec3 p(box.lower.x + uniform() * (box.upper.x - box.lower.x),
                  box.lower.y + uniform() * (box.upper.y - box.lower.y),
                  box.lower.z + uniform() * (box.upper.z - box.lower.z));
    const DVec3 index = DVec3(worldToIndex * glm::dvec4(p, 1.0));
    const IVec3 cell(int(std::floor(index.x)), int(std::floor(index.y)), int(std::floor(index.z)));
    bool one = false;
    const float sub = frame.extinctionBounds->maxOverCells(cell, cell, one);
    const float block = blocksOnly.maxOverCells(cell, cell, one);
    const double kappa = integrator->sampleAt(p).extinction;
    ASSERT_LE(kappa, double(sub)) << "at " << p.x << ", " << p.y << ", " << p.z;
    ASSERT_LE(sub, block);
    nonzero += block > 0.0f;
    tighter += sub < 0.5f * block;
  }
  EXPECT_GT(nonzero, 1000);
  EXPECT_GT(tighter, nonzero / 10) << tighter << " of " << nonzero;
}

TEST(ExtinctionBounds, EstimateIsTheDenseBoxOfTheBlocksAndTheirLowerNeighbours) {
  volume::BlockRanges ranges;
  ranges.fieldCount = 1;
  ranges.background = {0.0f};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), 0.0);  // no blocks, nothing held
  // Blocks at block coordinates (0, 0, 0) and (3, 1, 0): the box [-1, 3] x [-1, 1] x [-1, 0].
  ranges.origins = {IVec3(0), IVec3(24, 8, 0)};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), 5.0 * 3.0 * 2.0 * 4.0);
  // 256^3 blocks (2^24, 64 MiB) are built; one block more along x and nothing is.
  ranges.origins = {IVec3(0), IVec3(8 * 254)};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), double(1 << 24) * 4.0);
  ranges.origins = {IVec3(0), IVec3(8 * 255, 8 * 254, 8 * 254)};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), 0.0);
  // Negative block coordinates too (arithmetic shift).
  ranges.origins = {IVec3(-16, -8, 0), IVec3(0)};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), 4.0 * 3.0 * 2.0 * 4.0);
  // Sub-block bounds: 8 floats more per block, while 8x the box stays within the cap.
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges, true), 9.0 * 4.0 * 3.0 * 2.0 * 4.0);
  ranges.origins = {IVec3(0), IVec3(8 * 254)};
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges, true), double(1 << 24) * 4.0);
  ranges.incomplete = true;  // skipping falls back: no bounds
  EXPECT_EQ(volume::ExtinctionBounds::estimateBytes(ranges), 0.0);
}

}  // namespace
}  // namespace mfrt
