// See extinction_bounds.h.
#include "volume/extinction_bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/optical_sample.h"
#include <tbb/parallel_for.h>

#include "volume/block_ranges.h"
#include "volume/cascaded_decoder.h"
#include "volume/opacity_bound.h"
#include "volume/optical_model.h"
#include "volume/volume_classifier.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {
static_assert(BlockRanges::kBlockSize == 8, "blocks are found by a shift of 3");
constexpr long long kMaxBlocks = 1ll << 24;  // 64 MiB of floats: beyond that, no bounds

/// The box, in block coordinates, of the candidate blocks of regionOpacityBounds(): every
/// block of `ranges` and its - neighbours, [min - 1, max]. Empty (`false`) without blocks.
bool candidateBox(const BlockRanges& ranges, IVec3& lo, IVec3& dims) {
  if (ranges.origins.empty()) return false;
  IVec3 l(std::numeric_limits<int>::max()), h(std::numeric_limits<int>::min());
  for (const IVec3& o : ranges.origins) {
    const IVec3 b(o.x >> 3, o.y >> 3, o.z >> 3);
    l = glm::min(l, b);
    h = glm::max(h, b);
  }
  lo = l - IVec3(1);
  dims = h - lo + IVec3(1);
  return true;
}

double boxBlocks(const IVec3& dims) { return double(dims.x) * dims.y * dims.z; }

/// The sub-block bounds are built only while their box (8 per block) stays within the cap.
bool subBlocksFit(const IVec3& dims) { return 8.0 * boxBlocks(dims) <= double(kMaxBlocks); }

/// The extinction bound of opacity bound `alpha`: the same maps as the integrator's optical(),
/// monotone in alpha, so the bound carries; rounded up so float storage never lowers it.
float extinctionBound(double alpha, const OpticalModel& model) {
  const double kappa = model.kind == OpticalModel::Kind::Opacity ? core::extinctionFromOpacity(alpha, model.opacityUnit)
                                                                 : alpha * model.extinctionScale;
  const float k = float(kappa);
  return double(k) >= kappa ? k : std::nextafter(k, std::numeric_limits<float>::infinity());
}
}  // namespace

double ExtinctionBounds::estimateBytes(const BlockRanges& ranges, bool subBlocks) {
  IVec3 lo, dims;
  if (ranges.incomplete || !candidateBox(ranges, lo, dims)) return 0.0;
  const double blocks = boxBlocks(dims);
  if (blocks > double(kMaxBlocks)) return 0.0;
  return (subBlocks && subBlocksFit(dims) ? 9.0 : 1.0) * blocks * sizeof(float);
}

bool ExtinctionBounds::subBlocksPossible(const Volume& volume, const VolumeClassifier& classifier) {
  const Volume::Impl& impl = volume.impl();
  bool any = false;
  for (std::size_t i = 0; i < CascadedDecoder::kSlotCount; ++i) {
    const int f = classifier.slotField(i);
    if (f < 0) continue;
    const FieldStorage& storage = impl.fields[std::size_t(f)];
    if (!storage.bricks || !storage.onReferenceLattice) return false;
    any = true;
  }
  return any;
}

std::shared_ptr<const ExtinctionBounds> ExtinctionBounds::build(const BlockRanges& ranges,
                                                                const VolumeClassifier& classifier,
                                                                const OpticalModel& model,
                                                                const Volume* volume) {
  const RegionOpacityBounds regions = regionOpacityBounds(ranges, classifier);
  if (regions.fellBack) return nullptr;
  auto out = std::make_shared<ExtinctionBounds>();
  if (regions.origins.empty()) return out;  // nothing visible: every bound 0
  // The box of the candidates, computed from the ranges as estimateBytes() does (the
  // candidates are the ranges' blocks and their - neighbours).
  IVec3 lo, dims;
  candidateBox(ranges, lo, dims);
  if (boxBlocks(dims) > double(kMaxBlocks)) return nullptr;
  out->m_lowBlock = lo;
  out->m_dims = dims;
  out->m_kappa.assign(std::size_t(dims.x) * dims.y * dims.z, 0.0f);
  for (std::size_t i = 0; i < regions.origins.size(); ++i) {
    const IVec3 b = shift(regions.origins[i], 3) - lo;
    out->m_kappa[(std::size_t(b.z) * dims.y + b.y) * dims.x + b.x] = extinctionBound(regions.alphaHi[i], model);
  }
  if (!volume || !subBlocksPossible(*volume, classifier) || !subBlocksFit(dims)) return out;

  // Sub-blocks: each candidate block's eight 4^3 sub-blocks, bounded through the decoder by
  // interval arithmetic (decodedOpacityInterval) from their own 5^3 voxels (the bricks hold
  // them, apron included), and never above their block's bound (which also used exact label
  // sets): both are upper bounds of every sample there. Sub-blocks of blocks that are not
  // candidates read only the background and keep 0, as their blocks do.
  const Volume::Impl& impl = volume->impl();
  const IVec3 subDims = dims * 2;
  out->m_subKappa.assign(std::size_t(subDims.x) * subDims.y * subDims.z, 0.0f);
  tbb::parallel_for(std::size_t(0), regions.origins.size(), [&](std::size_t i) {
    const IVec3& o = regions.origins[i];
    const IVec3 b = shift(o, 3) - lo;
    const float blockBound = out->m_kappa[(std::size_t(b.z) * dims.y + b.y) * dims.x + b.x];
    for (int s = 0; s < 8; ++s) {
      const IVec3 d(s & 1, (s >> 1) & 1, s >> 2);
      const IVec3 so = o + 4 * d;
      Vec2 slots[CascadedDecoder::kSlotCount];
      bool exact = true;
      for (std::size_t k = 0; k < CascadedDecoder::kSlotCount; ++k) {
        const int f = classifier.slotField(k);
        slots[k] = Vec2(0.0f);
        if (f >= 0) exact = exact && impl.fields[std::size_t(f)].bricks->subBlockRange(so.x, so.y, so.z, slots[k].x, slots[k].y);
      }
      float bound = blockBound;
      if (exact) bound = std::min(bound, extinctionBound(decodedOpacityInterval(classifier.decoder(), slots).hi, model));
      const IVec3 sb = 2 * b + d;
      out->m_subKappa[(std::size_t(sb.z) * subDims.y + sb.y) * subDims.x + sb.x] = bound;
    }
  });
  return out;
}

}  // namespace mfrt::volume
