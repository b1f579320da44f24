// Counters of the work a frame did, so claims about cost are shown, not made.
// Each tile counts locally and adds into the frame's totals once (no shared atomics
// in the sample loop).
#pragma once

#include <cstdint>

namespace mfrt::core {

/// Work counted over a frame (or a tile, before merging).
struct RenderStats {
  std::uint64_t rays = 0;               ///< primary rays
  std::uint64_t samples = 0;            ///< volume samples (decoder evaluations)
  std::uint64_t subdivisions = 0;       ///< adaptive span subdivisions
  std::uint64_t earlyTerminations = 0;  ///< rays stopped at the transparency cut-off
  std::uint64_t depthCapHits = 0;       ///< spans still above the threshold at the depth cap
  std::uint64_t sampleCapHits = 0;      ///< rays that hit the per-ray sample cap
  std::uint64_t degenerateSteps = 0;    ///< rays where t + step == t (far origin)
  std::uint64_t surfaceQueries = 0;     ///< Embree closest-hit queries
  std::uint64_t surfaceHits = 0;
  std::uint64_t intervalQueries = 0;    ///< Embree ray-setup queries (occupied intervals)
  std::uint64_t intervals = 0;          ///< occupied intervals integrated
  std::uint64_t gradientEvaluations = 0;  ///< volume gradients (lit samples only)
  std::uint64_t shadowRays = 0;         ///< light visibility queries (one per light per shaded point)
  std::uint64_t surfaceLayers = 0;      ///< semi-transparent surface hits composited
  std::uint64_t tensorPixels = 0;       ///< pixels filtered by eq. (29) (filter type tensor)
  std::uint64_t tensorFallbacks = 0;    ///< of those, traced explicitly instead (see docs)
  std::uint64_t tensorClamps = 0;       ///< of those, T(N) or C(N) clamped to its range
  std::uint64_t adaptivePixels = 0;     ///< pixels under the neighbour rule (neighbourThreshold)
  std::uint64_t refinedPixels = 0;      ///< of those, traced with the N x N kernel
  // Per frame, not per ray: the ray-setup geometry (empty-space skipping).
  std::uint64_t regionBoxes = 0;        ///< boxes given to Embree for ray setup
  std::uint64_t visibleBlocks = 0;      ///< 8^3 blocks whose decoded opacity bound is > 0
  std::uint64_t skippedBlocks = 0;      ///< 8^3 blocks with stored voxels proven invisible

  RenderStats& operator+=(const RenderStats& o) {
    rays += o.rays;
    samples += o.samples;
    subdivisions += o.subdivisions;
    earlyTerminations += o.earlyTerminations;
    depthCapHits += o.depthCapHits;
    sampleCapHits += o.sampleCapHits;
    degenerateSteps += o.degenerateSteps;
    surfaceQueries += o.surfaceQueries;
    surfaceHits += o.surfaceHits;
    intervalQueries += o.intervalQueries;
    intervals += o.intervals;
    gradientEvaluations += o.gradientEvaluations;
    shadowRays += o.shadowRays;
    surfaceLayers += o.surfaceLayers;
    tensorPixels += o.tensorPixels;
    tensorFallbacks += o.tensorFallbacks;
    tensorClamps += o.tensorClamps;
    adaptivePixels += o.adaptivePixels;
    refinedPixels += o.refinedPixels;
    regionBoxes += o.regionBoxes;
    visibleBlocks += o.visibleBlocks;
    skippedBlocks += o.skippedBlocks;
    return *this;
  }
};

}  // namespace mfrt::core
