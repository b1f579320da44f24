// See extinction_bounds.h.
#include "volume/extinction_bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/optical_sample.h"
#include "volume/block_ranges.h"
#include "volume/opacity_bound.h"
#include "volume/optical_model.h"

namespace mfrt::volume {
namespace {
static_assert(BlockRanges::kBlockSize == 8, "blockOf divides by 8 with a shift");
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
}  // namespace

double ExtinctionBounds::estimateBytes(const BlockRanges& ranges) {
  IVec3 lo, dims;
  if (ranges.incomplete || !candidateBox(ranges, lo, dims)) return 0.0;
  const double blocks = boxBlocks(dims);
  return blocks > double(kMaxBlocks) ? 0.0 : blocks * sizeof(float);
}

std::shared_ptr<const ExtinctionBounds> ExtinctionBounds::build(const BlockRanges& ranges,
                                                                const VolumeClassifier& classifier,
                                                                const OpticalModel& model) {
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
    const IVec3& o = regions.origins[i];
    const IVec3 b = blockOf(o) - lo;
    const double alpha = regions.alphaHi[i];
    // The same maps as the integrator's optical(): monotone in alpha, so the bound carries.
    const double kappa = model.kind == OpticalModel::Kind::Opacity
                             ? core::extinctionFromOpacity(alpha, model.opacityUnit)
                             : alpha * model.extinctionScale;
    // Round up so float storage never lowers the bound.
    const float k = float(kappa);
    out->m_kappa[(std::size_t(b.z) * dims.y + b.y) * dims.x + b.x] =
        double(k) >= kappa ? k : std::nextafter(k, std::numeric_limits<float>::infinity());
  }
  return out;
}

}  // namespace mfrt::volume
