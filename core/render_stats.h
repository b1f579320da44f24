// Counters of the work a frame did, so claims about cost are shown, not made. Each counter
// is declared once, with its name and meaning, in MFRT_RENDER_COUNTERS below (pbrt-v4's
// STAT_COUNTER is the model): the struct's members, the merge of tiles, the JSON of
// `mfrt render --stats` and of the library (statsToJson), the Python module's dict and the
// table in docs/performance.md all come from that one list (tests check the last).
// Each tile counts locally and adds into the frame's totals once (no shared atomics in the
// sample loop).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace mfrt::core {

/// X(name, meaning) for every counter, in the order they are reported. Per-ray and per-pixel
/// counters sum over tiles; the last four are per frame (the renderer sets them once).
#define MFRT_RENDER_COUNTERS(X)                                                                  \
  X(rays, "primary rays")                                                                        \
  X(samples, "volume samples (decoder evaluations)")                                             \
  X(subdivisions, "adaptive span subdivisions")                                                  \
  X(earlyTerminations, "rays stopped at the transparency cut-off")                               \
  X(depthCapHits, "spans still above the threshold at the depth cap")                            \
  X(sampleCapHits, "rays that hit the per-ray sample cap")                                       \
  X(degenerateSteps, "rays where t + step == t (far origin)")                                    \
  X(surfaceQueries, "Embree closest-hit queries")                                                \
  X(surfaceHits, "closest-hit queries that hit a surface")                                       \
  X(intervalQueries, "Embree ray-setup queries (occupied intervals)")                            \
  X(intervals, "occupied intervals integrated")                                                  \
  X(gradientEvaluations, "volume gradients (lit samples only)")                                  \
  X(shadowRays, "light visibility queries (one per light per shaded point)")                     \
  X(surfaceLayers, "semi-transparent surface hits composited")                                   \
  X(tensorPixels, "pixels filtered by eq. (29) (filter type tensor)")                            \
  X(tensorFallbacks, "of those, traced explicitly instead")                                      \
  X(tensorClamps, "of those, T(N) or C(N) clamped to its range")                                 \
  X(adaptivePixels, "pixels under the neighbour rule (neighbourThreshold)")                      \
  X(refinedPixels, "of those, traced with the N x N kernel")                                     \
  X(aovSamples, "volume classifications of the depth/normal AOV pass (7 a step with normals)")   \
  X(regionBoxes, "per frame: boxes given to Embree for ray setup")                               \
  X(visibleBlocks, "per frame: 8^3 blocks whose decoded opacity bound is > 0")                   \
  X(skippedBlocks, "per frame: 8^3 blocks with stored voxels proven invisible")                  \
  X(nonFiniteVoxelValues, "per frame: NaN/Inf voxel values replaced by the background at load")

/// Work counted over a frame (or a tile, before merging). Members: see MFRT_RENDER_COUNTERS.
struct RenderStats {
#define MFRT_DECLARE_COUNTER(name, meaning) std::uint64_t name = 0;
  MFRT_RENDER_COUNTERS(MFRT_DECLARE_COUNTER)
#undef MFRT_DECLARE_COUNTER

  /// One row of the counter table: the key (as in --stats), its meaning, its member.
  struct Counter {
    const char* name;
    const char* meaning;
    std::uint64_t RenderStats::*member;
  };
#define MFRT_COUNT_COUNTER(name, meaning) +1
  static constexpr std::size_t kCounterCount = 0 MFRT_RENDER_COUNTERS(MFRT_COUNT_COUNTER);
#undef MFRT_COUNT_COUNTER
  /// Every counter, in report order.
  static const std::array<Counter, kCounterCount>& counters();

  RenderStats& operator+=(const RenderStats& o) {
    for (const Counter& c : counters()) this->*c.member += o.*c.member;
    return *this;
  }
};

inline const std::array<RenderStats::Counter, RenderStats::kCounterCount>& RenderStats::counters() {
#define MFRT_COUNTER_ROW(name, meaning) Counter{#name, meaning, &RenderStats::name},
  static const std::array<Counter, kCounterCount> table{{MFRT_RENDER_COUNTERS(MFRT_COUNTER_ROW)}};
#undef MFRT_COUNTER_ROW
  return table;
}

}  // namespace mfrt::core
