// How shadow rays find the occupied volume. A primary ray queries the occupied boxes once per
// pixel; a shadow ray is cast per lit sample per light (2.4 M of them against 262 k pixels in
// tools/compare-vdb-render.sh's frame), is short, and often ends early in dense matter. There
// the box query (Embree over a few hundred boxes, then sorting and merging the pieces) costs
// more than the empty samples it saves, and marching the one box around everything visible is
// faster. Where shadow rays cross long empty stretches (sparse features far apart) the query
// pays. Both ways the same samples fall where the opacity can be > 0 (docs/skipping.md).
#pragma once

#include <vector>

#include "core/light.h"
#include "core/math.h"

namespace mfrt::accel {
class RegionScene;
}

namespace mfrt::scenes {

/// What one shadow ray's box query costs, in shadow samples: the crossover measured on lit
/// blobs far apart and on the study scenes (docs/skipping.md, "Shadow rays"): bounds were faster
/// at an expected saving of 3.7-18.5 samples, the query from 25.7 on.
constexpr double kBoxQueryCostInSamples = 20.0;

/// Pilot shadow rays `"auto"` decides by (fixed seed: the same choice every run).
constexpr int kPilotShadowRays = 256;

/// The figures `"auto"` decides by, kept for --stats.
struct ShadowSkippingChoice {
  bool boxes = true;                ///< query the occupied boxes (else march their bounding box)
  double expectedSavedSamples = 0;  ///< empty shadow samples a query saves, mean of the pilots
};

/// The smallest box holding every box of `boxes` (empty when they all are).
Box3 boundingBox(const std::vector<Box3>& boxes);

/// Whether shadow rays should query `regions` (the scene over the disjoint world boxes
/// `occupied`, as volume::visibleRegions merges them) or march the boxes' bounding box, at
/// shadow step `step` (world units) towards `lights`: kPilotShadowRays pilot rays from points
/// spread over the boxes (by volume, fixed seed) to each light measure the empty length the
/// query skips, beyond the bounding box's chord; the query is taken when it saves more than
/// kBoxQueryCostInSamples samples on average. Early termination is ignored, so the saving is
/// overestimated and the rule leans towards the query.
ShadowSkippingChoice chooseShadowSkipping(const accel::RegionScene& regions, const std::vector<Box3>& occupied,
                                          const std::vector<core::Light>& lights, double step);

}  // namespace mfrt::scenes
