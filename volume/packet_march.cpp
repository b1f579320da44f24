// The packet kernel (packet_march.h), compiled once per instruction set by Highway's
// foreach_target and dispatched at run time to the best one the CPU supports.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "volume/packet_march.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

#include "core/ray_marcher.h"
#include "volume/extinction_bounds.h"
#include "volume/packet_march.h"

#ifndef MFRT_PACKET_MARCH_SHARED
#define MFRT_PACKET_MARCH_SHARED
namespace mfrt::volume::packet_detail {
/// Lanes of the widest vector any x86 target has (AVX-512: 16 floats). HWY_MAX_BYTES is the
/// current target's, and this block is compiled once, so it cannot size arrays for all.
constexpr std::size_t kMaxLanes = 16;
/// Gathers read every lane, also lanes whose value is then discarded: such lanes read index
/// 0 of this array where the real one may be empty (a grid with no bricks or blocks).
alignas(64) inline const float kZeroFloats[1] = {0.0f};
alignas(64) inline const std::int32_t kZeroSlots[1] = {0};
/// Brick offsets of a cell's corners from its lower corner (z fastest, then y, x; 9^3).
constexpr int kDz = 1, kDy = 9, kDx = 81, kBrickValues = 729;
/// One span of the error-controlled march: its ends and their optics (extinction, red,
/// green, blue), its depth, its extinction bound once known, and its halves once refined.
struct EstimatedSpan {
  double u, v;
  float a[4], b[4];
  float kappaMax;
  std::int32_t firstHalf;  ///< index of its first half (the second follows), or -1: a leaf
  std::int16_t depth;
  bool hasBound;  ///< kappaMax known: queried, or the parent's from one block (the same value)
  bool oneBlock;  ///< the bound came from one block (sub-block): the halves inherit it
};


}  // namespace mfrt::volume::packet_detail

namespace mfrt::volume {
/// marchEstimatedPackets' working lists, reused from interval to interval.
struct EstimatedMarchScratch::Lists {
  std::vector<packet_detail::EstimatedSpan> spans;  ///< the batch's base spans, then every half made
  std::vector<std::int32_t> pending, next, needsMid, stack;
  std::vector<double> midT;
  std::vector<float> mid[4];
  std::vector<char> halvesAreLeaves;  ///< per midpoint of a level
};
EstimatedMarchScratch::EstimatedMarchScratch() : lists(std::make_unique<Lists>()) {}
EstimatedMarchScratch::~EstimatedMarchScratch() = default;
}  // namespace mfrt::volume
#endif

HWY_BEFORE_NAMESPACE();
namespace mfrt {
namespace volume {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using namespace packet_detail;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;
using MI = hn::Mask<DI>;
static_assert(HWY_MAX_BYTES / sizeof(float) <= kMaxLanes, "packet arrays too small for this target");

/// The optics of W samples: extinction and effective colour.
struct SampleLanes {
  VF kappa, red, green, blue;
};

/// Per-interval constants of the trilinear read, as vectors.
struct BrickLanesSetup {
  const float* bricks;
  const std::int32_t* slots;
  const float* constants;
  VF background;
  VI cellLoMinus1[3], cellHi[3], origin[3];
  VI blocks0, blocks1;
};

/// Pairs of adjacent floats at W element indices: lo[i] = base[index[i]], hi[i] =
/// base[index[i] + 1], by W/2-lane 64-bit gathers (half the elements of two float gathers;
/// gathers dominate the kernel's profile) and a deinterleave.
HWY_INLINE void gatherPairs(const float* base, VI index, VF& lo, VF& hi) {
  const DF df;
#if HWY_TARGET == HWY_SCALAR
  const DI di;
  lo = hn::GatherIndex(df, base, index);
  hi = hn::GatherIndex(df, base, index + hn::Set(di, 1));
#else
  const hn::Repartition<std::int64_t, DF> d64;
  const hn::Half<DI> dh;
  const VI bytes = hn::ShiftLeft<2>(index);
  const auto* pairs = reinterpret_cast<const std::int64_t*>(base);
  const auto a = hn::GatherOffset(d64, pairs, hn::PromoteTo(d64, hn::LowerHalf(dh, bytes)));
  const auto b = hn::GatherOffset(d64, pairs, hn::PromoteTo(d64, hn::UpperHalf(dh, bytes)));
  const VF fa = hn::BitCast(df, a), fb = hn::BitCast(df, b);
  lo = hn::ConcatEven(df, fb, fa);
  hi = hn::ConcatOdd(df, fb, fa);
#endif
}

/// Where W cells' voxels are: each lane's offset into the bricks (0 where it has none),
/// whether it has a brick, and the value of lanes without one (a constant block, or the
/// background outside the grid's cells).
struct CellLanes {
  VI base;
  MF isBrick;
  VF constant;
};

/// One gather of the block table and, where a lane needs it, one of the constants.
HWY_INLINE CellLanes locateCells(const BrickLanesSetup& s, const VI c[3]) {
  const DF df;
  const DI di;
  MI inRange = hn::And(c[0] > s.cellLoMinus1[0], c[0] < s.cellHi[0]);
  inRange = hn::And(inRange, hn::And(c[1] > s.cellLoMinus1[1], c[1] < s.cellHi[1]));
  inRange = hn::And(inRange, hn::And(c[2] > s.cellLoMinus1[2], c[2] < s.cellHi[2]));
  const VI i = c[0] - s.origin[0], j = c[1] - s.origin[1], k = c[2] - s.origin[2];
  const VI block = hn::IfThenElseZero(
      inRange, (hn::ShiftRight<3>(k) * s.blocks1 + hn::ShiftRight<3>(j)) * s.blocks0 + hn::ShiftRight<3>(i));
  const VI slot = hn::GatherIndex(di, s.slots, block);
  const MI isBrick = hn::And(inRange, slot > hn::Set(di, -1));
  const MI isConstant = hn::AndNot(isBrick, inRange);  // in range, slot < 0
  CellLanes out;
  out.constant = s.background;
  if (!hn::AllFalse(di, isConstant)) {
    const VI constantIndex = hn::IfThenElseZero(isConstant, hn::Set(di, -1) - slot);
    out.constant = hn::IfThenElse(hn::RebindMask(df, isConstant), hn::GatherIndex(df, s.constants, constantIndex),
                                  s.background);
  }
  const VI seven = hn::Set(di, 7);
  out.base = hn::IfThenElseZero(
      isBrick, slot * hn::Set(di, kBrickValues) +
                   (hn::And(i, seven) * hn::Set(di, kDx) + hn::And(j, seven) * hn::Set(di, kDy) + hn::And(k, seven)));
  out.isBrick = hn::RebindMask(df, isBrick);
  return out;
}

HWY_INLINE VF lerp(VF a, VF b, VF t) { return a + t * (b - a); }

/// The cell's eight voxels as four z-pairs (z and z + 1 are adjacent in a brick): pair
/// gathers at x, y offsets (0,0), (0,1), (1,0), (1,1); lo is z, hi z + 1.
HWY_INLINE void gatherCorners(const BrickLanesSetup& s, VI base, VF lo[4], VF hi[4]) {
  const DI di;
  constexpr int kOffsets[4] = {0, kDy, kDx, kDx + kDy};
  for (int n = 0; n < 4; ++n) gatherPairs(s.bricks, base + hn::Set(di, kOffsets[n]), lo[n], hi[n]);
}

/// W trilinear values at cells c (integer lower corners) and fractions u: exactly
/// BrickGrid::sample's interpolation order (z, then y, then x) in float.
HWY_INLINE VF trilinear(const BrickLanesSetup& s, const VI c[3], const VF u[3]) {
  const CellLanes cell = locateCells(s, c);
  VF lo[4], hi[4];
  gatherCorners(s, cell.base, lo, hi);
  const VF c00 = lerp(lo[0], hi[0], u[2]), c01 = lerp(lo[1], hi[1], u[2]);
  const VF c10 = lerp(lo[2], hi[2], u[2]), c11 = lerp(lo[3], hi[3], u[2]);
  const VF value = lerp(lerp(c00, c01, u[1]), lerp(c10, c11, u[1]), u[0]);
  return hn::IfThenElse(cell.isBrick, value, cell.constant);
}

/// The cell's eight voxels as trilinear() reads them, a lane without a brick holding its
/// constant in every corner.
HWY_INLINE void cellValues(const BrickLanesSetup& s, const VI c[3], VF lo[4], VF hi[4]) {
  const CellLanes cell = locateCells(s, c);
  gatherCorners(s, cell.base, lo, hi);
  for (int n = 0; n < 4; ++n) {
    lo[n] = hn::IfThenElse(cell.isBrick, lo[n], cell.constant);
    hi[n] = hn::IfThenElse(cell.isBrick, hi[n], cell.constant);
  }
}

/// Trilinear interpolation (z, then y, then x) of corner values given as z-pairs.
HWY_INLINE VF interpolateCorners(const VF lo[4], const VF hi[4], const VF u[3]) {
  const VF c00 = lerp(lo[0], hi[0], u[2]), c01 = lerp(lo[1], hi[1], u[2]);
  const VF c10 = lerp(lo[2], hi[2], u[2]), c11 = lerp(lo[3], hi[3], u[2]);
  return lerp(lerp(c00, c01, u[1]), lerp(c10, c11, u[1]), u[0]);
}

/// trilinear() and the exact gradient of the trilinear interpolant in index space, from
/// the same eight voxels (the scalar kernel's GradientMethod::Analytic). Each component is
/// the interpolation of voxel differences along its axis, never a difference of two
/// interpolated values: where the field is nearly flat, the latter would be float rounding
/// of the values (~1e-7 of them) and the normal's direction noise.
HWY_INLINE VF trilinearWithGradient(const BrickLanesSetup& s, const VI c[3], const VF u[3], VF gradient[3]) {
  VF lo[4], hi[4];
  cellValues(s, c, lo, hi);
  // Pair n holds corners (x, y) = (n >> 1, n & 1), z in lo (0) and hi (1).
  const VF dz[4] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], hi[3] - lo[3]};
  const VF dyLo[2] = {lo[1] - lo[0], lo[3] - lo[2]}, dyHi[2] = {hi[1] - hi[0], hi[3] - hi[2]};
  const VF dxLo[2] = {lo[2] - lo[0], lo[3] - lo[1]}, dxHi[2] = {hi[2] - hi[0], hi[3] - hi[1]};
  gradient[0] = lerp(lerp(dxLo[0], dxHi[0], u[2]), lerp(dxLo[1], dxHi[1], u[2]), u[1]);
  gradient[1] = lerp(lerp(dyLo[0], dyHi[0], u[2]), lerp(dyLo[1], dyHi[1], u[2]), u[0]);
  gradient[2] = lerp(lerp(dz[0], dz[1], u[1]), lerp(dz[2], dz[3], u[1]), u[0]);
  return interpolateCorners(lo, hi, u);
}

/// (v(p + e_a) - v(p - e_a)) / 2 with e_a one voxel along axis a (the scalar kernel's
/// GradientMethod::CentralDifference): the same fractions one cell up and one down, the
/// corner differences interpolated (so a flat field gives an exact zero, as above).
HWY_INLINE VF centralDifference(const BrickLanesSetup& s, const VI c[3], const VF u[3], int a) {
  const DF df;
  const DI di;
  VI up[3] = {c[0], c[1], c[2]}, down[3] = {c[0], c[1], c[2]};
  up[a] = c[a] + hn::Set(di, 1);
  down[a] = c[a] - hn::Set(di, 1);
  VF upLo[4], upHi[4], downLo[4], downHi[4];
  cellValues(s, up, upLo, upHi);
  cellValues(s, down, downLo, downHi);
  for (int n = 0; n < 4; ++n) {
    upLo[n] = upLo[n] - downLo[n];
    upHi[n] = upHi[n] - downHi[n];
  }
  return hn::Set(df, 0.5f) * interpolateCorners(upLo, upHi, u);
}

/// Table indices of W field values (LookupTable::index, in float).
HWY_INLINE VI tableIndex(const PacketOptics& o, VF value) {
  const DF df;
  const DI di;
  const VF x = hn::MulAdd(value - hn::Set(df, float(o.lo)), hn::Set(df, float(o.scale)), hn::Set(df, 0.5f));
  const MF below = hn::Not(x >= hn::Zero(df));  // also NaN
  const MF above = x >= hn::Set(df, float(o.limit));
  // Clamp before converting, so discarded lanes stay in int range.
  const VF clamped = hn::Min(hn::Max(x, hn::Zero(df)), hn::Set(df, float(o.limit)));
  VI index = hn::ConvertTo(di, clamped);  // truncation: floor for x >= 0
  index = hn::IfThenElse(hn::RebindMask(di, below), hn::Set(di, o.below), index);
  return hn::IfThenElse(hn::RebindMask(di, above), hn::Set(di, o.above), index);
}

/// The precomputed optics of W table indices, packed (extinction, red, green, blue) per
/// entry: two pair gathers.
HWY_INLINE SampleLanes gatherOptics(const PacketOptics& o, VI index) {
  const DI di;
  const VI at = hn::ShiftLeft<2>(index);
  SampleLanes out;
  gatherPairs(o.packed, at, out.kappa, out.red);
  gatherPairs(o.packed, at + hn::Set(di, 2), out.green, out.blue);
  return out;
}

/// Table index and optics of W field values.
HWY_INLINE SampleLanes classify(const PacketOptics& o, VF value) { return gatherOptics(o, tableIndex(o, value)); }

/// Lane permute indices: lane i takes lane max(i - shift, 0). Built in registers (a table
/// written lane by lane and loaded back as a vector stalls store forwarding, once per interval:
/// 3 % of the vdb_render comparison frame's shadow rays).
HWY_INLINE auto laneMoveDown(std::size_t shift) {
  const DI di;
  return hn::IndicesFromVec(DF(), hn::Max(hn::Iota(di, 0) - hn::Set(di, std::int32_t(shift)), hn::Zero(di)));
}

/// Lane permute indices taking the last lane into every lane.
HWY_INLINE auto laneBroadcastLast() {
  const DI di;
  return hn::IndicesFromVec(DF(), hn::Set(di, std::int32_t(hn::Lanes(di) - 1)));
}

/// Inclusive prefix sum over the lanes of a vector: log2(W) steps, each adding the vector
/// moved up by 1, 2, 4, ... lanes (full-width lane permutes, built once per interval).
class PrefixSum {
 public:
  PrefixSum() {
    for (std::size_t shift = 1; shift < hn::Lanes(DF()); shift *= 2, ++m_steps) m_moves[m_steps] = laneMoveDown(shift);
  }
  VF operator()(VF v) const {
    const DF df;
    for (std::size_t step = 0, shift = 1; step < m_steps; ++step, shift *= 2)
      v = v + hn::IfThenZeroElse(hn::FirstN(df, shift), hn::TableLookupLanes(v, m_moves[step]));
    return v;
  }

 private:
  using Moves = decltype(laneMoveDown(1));
  Moves m_moves[8];
  std::size_t m_steps = 0;
};

/// The lit kernel's per-ray constants as vectors: the gradient's map to world space, the
/// direction to the eye, and (directional lights without shadows) each light's direction
/// and radiance, the same for every lane.
struct LitLanesSetup {
  const PacketLighting* in = nullptr;
  VF toWorld[3][3];  ///< [j][i]: d(index_i)/d(world_j)
  VF toEye[3];
  std::size_t lights = 0;
  bool perLane = false;  ///< point lights or shadows: directions and radiance per lane
  VF direction[core::kMaxLights][3], radiance[core::kMaxLights][3];
  /// perLane: each lane's light directions and radiance, filled per packet.
  alignas(64) float laneDirection[core::kMaxLights][3][kMaxLanes];
  alignas(64) float laneRadiance[core::kMaxLights][3][kMaxLanes];
};

HWY_INLINE LitLanesSetup litSetup(const PacketLighting& in) {
  const DF df;
  LitLanesSetup L;
  L.in = &in;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) L.toWorld[j][i] = hn::Set(df, float(in.gradientFromWorld[j][i]));
    L.toEye[j] = hn::Set(df, float(-in.worldDirection[j]));
  }
  L.lights = std::min(in.lightCount, core::kMaxLights);
  L.perLane = in.visibility != nullptr;
  for (std::size_t i = 0; i < L.lights; ++i) {
    if (in.lights[i].kind != core::Light::Kind::Directional) L.perLane = true;
    DVec3 toLight;
    double distance = 0.0;
    in.lights[i].toLight(DVec3(0.0), toLight, distance);
    const DVec3 radiance = in.lights[i].radiance(distance);
    for (int a = 0; a < 3; ++a) {
      L.direction[i][a] = hn::Set(df, float(toLight[a]));
      L.radiance[i][a] = hn::Set(df, float(radiance[a]));
    }
  }
  return L;
}

/// Eq. (14-15) on W samples (volume/shading.h's normalWeightedModulation in float): the
/// value and its gradient, the table entry's optics and opacity, the lights, then the
/// modulated opacity and colour and the extinction of the modulated opacity. Lanes with
/// a = 0 stay as the table has them (transparent and black), as in the scalar kernel.
/// `t`: each lane's ray parameter (point lights and shadows, in double); lanes from `valid`
/// on repeat lane valid - 1 (the lane broadcast of the next packet's front sample reads
/// the last lane). `shadedLanes`: the lanes lit (a > 0), for the gradient count.
HWY_INLINE SampleLanes litSample(const BrickLanesSetup& s, const PacketOptics& o, LitLanesSetup& L,
                                 const VI c[3], const VF u[3], const double* t, std::size_t valid,
                                 MF& shadedLanes) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  const PacketLighting& in = *L.in;
  const NwmSettings& nwm = *in.nwm;
  VF gi[3];
  VF value;
  if (!in.centralDifference) {
    value = trilinearWithGradient(s, c, u, gi);
  } else {
    value = trilinear(s, c, u);
    for (int a = 0; a < 3; ++a) gi[a] = centralDifference(s, c, u, a);
  }
  const VI index = tableIndex(o, value);
  const SampleLanes table = gatherOptics(o, index);
  const VF a = hn::GatherIndex(df, in.alphas, index);
  const MF lit = a > hn::Zero(df);
  shadedLanes = lit;
  if (hn::AllFalse(df, lit)) return table;

  // n = -grad v in world space (chain rule through the affine map), |n| and n^.
  VF normal[3];
  for (int j = 0; j < 3; ++j)
    normal[j] = hn::Neg(hn::MulAdd(L.toWorld[j][0], gi[0], hn::MulAdd(L.toWorld[j][1], gi[1], L.toWorld[j][2] * gi[2])));
  const VF n2 = hn::MulAdd(normal[0], normal[0], hn::MulAdd(normal[1], normal[1], normal[2] * normal[2]));
  const VF n = hn::Sqrt(n2);

  // The lights at each lane: broadcast (directional, unshadowed) or per lane in double.
  auto& laneDirection = L.laneDirection;
  auto& laneRadiance = L.laneRadiance;
  if (L.perLane) {
    alignas(64) float alpha[kMaxLanes];
    hn::Store(a, df, alpha);
    const std::size_t filled = std::clamp<std::size_t>(valid, 1, lanes);
    for (std::size_t l = 0; l < filled; ++l) {
      const DVec3 x(in.worldOrigin[0] + t[l] * in.worldDirection[0], in.worldOrigin[1] + t[l] * in.worldDirection[1],
                    in.worldOrigin[2] + t[l] * in.worldDirection[2]);
      for (std::size_t i = 0; i < L.lights; ++i) {
        DVec3 toLight;
        double distance = 0.0;
        in.lights[i].toLight(x, toLight, distance);
        DVec3 radiance = in.lights[i].radiance(distance);
        // Shadows only where the sample is shaded at all (the scalar kernel's queries).
        if (in.visibility && alpha[l] > 0.0f) radiance *= in.visibility->visibility(x, i, toLight, distance);
        for (int k = 0; k < 3; ++k) {
          laneDirection[i][k][l] = float(toLight[k]);
          laneRadiance[i][k][l] = float(radiance[k]);
        }
      }
    }
    for (std::size_t l = filled; l < lanes; ++l)
      for (std::size_t i = 0; i < L.lights; ++i)
        for (int k = 0; k < 3; ++k) {
          laneDirection[i][k][l] = laneDirection[i][k][filled - 1];
          laneRadiance[i][k][l] = laneRadiance[i][k][filled - 1];
        }
  }
  const auto lightDirection = [&](std::size_t i, int k) {
    return L.perLane ? hn::Load(df, laneDirection[i][k]) : L.direction[i][k];
  };
  const auto lightRadiance = [&](std::size_t i, int k) {
    return L.perLane ? hn::Load(df, laneRadiance[i][k]) : L.radiance[i][k];
  };

  VF diffuse[3] = {hn::Zero(df), hn::Zero(df), hn::Zero(df)};
  VF specular[3] = {hn::Zero(df), hn::Zero(df), hn::Zero(df)};
  if (nwm.isotropic) {
    for (std::size_t i = 0; i < L.lights; ++i)
      for (int k = 0; k < 3; ++k) diffuse[k] = diffuse[k] + lightRadiance(i, k);
  } else {
    const MF hasNormal = hn::And(n > hn::Zero(df), n < hn::Set(df, std::numeric_limits<float>::infinity()));
    const VF inverse = hn::IfThenElseZero(hasNormal, hn::Set(df, 1.0f) / hn::IfThenElse(hasNormal, n, hn::Set(df, 1.0f)));
    const VF nHat[3] = {normal[0] * inverse, normal[1] * inverse, normal[2] * inverse};
    const VF shininess = hn::Set(df, float(nwm.shininess));
    for (std::size_t i = 0; i < L.lights; ++i) {
      const VF l[3] = {lightDirection(i, 0), lightDirection(i, 1), lightDirection(i, 2)};
      VF cosine = hn::MulAdd(nHat[0], l[0], hn::MulAdd(nHat[1], l[1], nHat[2] * l[2]));
      VF facing = hn::Set(df, 1.0f);  // sign of the normal that faces the light
      if (nwm.twoSided) {
        const MF back = cosine < hn::Zero(df);
        facing = hn::IfThenElse(back, hn::Set(df, -1.0f), facing);
        cosine = hn::Abs(cosine);
      }
      const MF on = hn::And(hasNormal, cosine > hn::Zero(df));
      if (hn::AllFalse(df, on)) continue;
      const VF h[3] = {l[0] + L.toEye[0], l[1] + L.toEye[1], l[2] + L.toEye[2]};
      const VF hl = hn::Sqrt(hn::MulAdd(h[0], h[0], hn::MulAdd(h[1], h[1], h[2] * h[2])));
      const MF hasHalf = hn::And(on, hl > hn::Zero(df));
      const VF ch = facing * hn::MulAdd(nHat[0], h[0], hn::MulAdd(nHat[1], h[1], nHat[2] * h[2])) /
                    hn::IfThenElse(hasHalf, hl, hn::Set(df, 1.0f));
      const MF highlight = hn::And(hasHalf, ch > hn::Zero(df));
      // ch^shininess = exp(shininess ln ch), ch in (0, 1].
      const VF power = hn::IfThenElseZero(
          highlight, hn::Exp(df, shininess * hn::Log(df, hn::IfThenElse(highlight, ch, hn::Set(df, 1.0f)))));
      const VF lambert = hn::IfThenElseZero(on, cosine);
      for (int k = 0; k < 3; ++k) {
        const VF r = lightRadiance(i, k);
        diffuse[k] = hn::MulAdd(r, lambert, diffuse[k]);
        specular[k] = hn::MulAdd(r, power, specular[k]);
      }
    }
  }
  // G(x, b) of section 4: const * |n| when enabled, else 1.
  const auto term = [&](const NwmTerm& g) { return g.enabled ? hn::Set(df, float(g.constant)) * n : hn::Set(df, 1.0f); };
  const VF g1 = term(nwm.opacity);
  const VF modulated = hn::Min(hn::Set(df, 1.0f), g1 * a);  // eq. (14)
  const VF emissive = hn::Set(df, float(nwm.kEmissive)) * term(nwm.emissive);
  const VF diffuseWeight = hn::Set(df, float(nwm.kDiffuse)) * term(nwm.diffuse);
  const VF specularWeight = hn::Set(df, float(nwm.kSpecular)) * term(nwm.specular) * a;
  const VF colour[3] = {table.red, table.green, table.blue};
  const MF opaque = modulated > hn::Zero(df);
  const VF inverseAlpha = hn::IfThenElseZero(opaque, hn::Set(df, 1.0f) / hn::IfThenElse(opaque, modulated, hn::Set(df, 1.0f)));
  VF effective[3];
  for (int k = 0; k < 3; ++k) {
    // eq. (15) on <c~> = c a, then the effective colour <c~>/<a>, clamped to [0, 1].
    const VF premultiplied = hn::MulAdd(hn::MulAdd(diffuseWeight, diffuse[k], emissive), colour[k] * a,
                                        specularWeight * specular[k] * hn::Set(df, float(nwm.specularColor[k])));
    effective[k] = hn::Min(hn::Max(premultiplied * inverseAlpha, hn::Zero(df)), hn::Set(df, 1.0f));
  }
  VF kappa;
  if (!in.opacityModel) {
    kappa = modulated * hn::Set(df, float(in.extinctionScale));
  } else if (!nwm.opacity.enabled) {
    kappa = table.kappa;  // the opacity is the table's: so is its extinction
  } else {
    // -ln(1 - a') = -ln(1 - a) - ln(1 - r), r = (a' - a)/(1 - a) = (g1 - 1) a/(1 - a): the
    // table's extinction (exact in double) plus a term that stays accurate as a' -> a,
    // where 1 - a' in float would lose the digits that matter near a = 1.
    const VF one = hn::Set(df, 1.0f);
    const VF unit = hn::Set(df, float(in.opacityUnit));
    const VF inf = hn::Set(df, std::numeric_limits<float>::infinity());
    const MF tableOpaque = hn::Not(a < one);
    const VF r = (g1 - one) * a / hn::IfThenElse(tableOpaque, one, one - a);
    const VF fromTable = table.kappa - hn::Log1p(df, hn::Neg(hn::Min(r, hn::Set(df, 0.5f)))) / unit;
    const VF direct = hn::Neg(hn::Log1p(df, hn::Neg(hn::Min(modulated, hn::Set(df, 0.99999994f))))) / unit;
    // Small r: the table's form; large r or an opaque entry: a' is far from a, direct.
    kappa = hn::IfThenElse(hn::And(hn::Not(tableOpaque), r <= hn::Set(df, 0.5f)), fromTable, direct);
    kappa = hn::IfThenElse(modulated >= one, inf, kappa);
    kappa = hn::IfThenElseZero(opaque, kappa);
  }
  SampleLanes out;
  out.kappa = hn::IfThenElse(lit, kappa, table.kappa);
  out.red = hn::IfThenElse(lit, effective[0], table.red);
  out.green = hn::IfThenElse(lit, effective[1], table.green);
  out.blue = hn::IfThenElse(lit, effective[2], table.blue);
  return out;
}

/// The bricks' arrays and bounds broadcast to the lanes.
BrickLanesSetup brickLanesSetup(const BrickView& bv) {
  const DF df;
  const DI di;
  BrickLanesSetup s;
  s.bricks = bv.bricks ? bv.bricks : kZeroFloats;
  s.slots = bv.slots ? bv.slots : kZeroSlots;
  s.constants = bv.constants ? bv.constants : kZeroFloats;
  s.background = hn::Set(df, bv.background);
  for (int a = 0; a < 3; ++a) {
    s.cellLoMinus1[a] = hn::Set(di, std::int32_t(bv.cellLo[a]) - 1);
    s.cellHi[a] = hn::Set(di, std::int32_t(bv.cellHi[a]));
    s.origin[a] = hn::Set(di, bv.voxelOrigin[a]);
  }
  s.blocks0 = hn::Set(di, std::int32_t(bv.blocks[0]));
  s.blocks1 = hn::Set(di, std::int32_t(bv.blocks[1]));
  return s;
}

/// The lanes' sample points, each in double as the scalar kernel computes it (p = o + t d,
/// floor and fraction in double, the fraction then float; the AVX2 and AVX-512 targets fuse
/// the multiply-add, as they did lane by lane): a sample's value does not depend on which
/// packet it falls in, so splitting an interval (skipping, bricks, host segments) moves an
/// image only by the packets' float sums, not by table bins flipping.
struct LanePoints {
  alignas(64) std::int32_t cell[3][kMaxLanes];
  alignas(64) float fraction[3][kMaxLanes];

  /// Places the W lanes at t[0..W) after setting t[valid..W) to t[valid - 1] (lanes past the
  /// valid ones repeat the last point, so their gathers stay in range); vector double
  /// arithmetic, two half packets per axis.
  void placeLanes(const PacketInterval& in, double* t, std::size_t valid) {
    using DD = hn::Repartition<double, DF>;
    const DD dd;
    const hn::Rebind<float, DD> dh;
    const hn::Rebind<std::int32_t, DD> dih;
    const std::size_t lanes = hn::Lanes(DF()), half = hn::Lanes(dd);
    for (std::size_t l = valid; l < lanes; ++l) t[l] = t[valid - 1];
    for (int a = 0; a < 3; ++a) {
      const auto o = hn::Set(dd, in.origin[a]), d = hn::Set(dd, in.direction[a]);
      for (std::size_t h = 0; h < lanes; h += half) {
        const auto p = hn::MulAdd(hn::LoadU(dd, t + h), d, o);
        const auto fl = hn::Floor(p);
        hn::StoreU(hn::DemoteTo(dih, fl), dih, cell[a] + h);
        hn::StoreU(hn::DemoteTo(dh, hn::Sub(p, fl)), dh, fraction[a] + h);
      }
    }
  }
  void load(VF u[3], VI c[3]) const {
    for (int a = 0; a < 3; ++a) {
      u[a] = hn::Load(DF(), fraction[a]);
      c[a] = hn::Load(DI(), cell[a]);
    }
  }
};

/// A shadow ray's packet of optical depths `tau` (0 outside `lanesIn`, the first `valid`
/// lanes): with a cut-off, kept up to and including the first lane whose running depth passes
/// `depthLimit` = -ln(cutoff) (the samples after it uncounted: the scalar march stops
/// there), then summed in double into `acc`. True when the ray terminated.
bool addPacketDepth(VF tau, MF lanesIn, std::size_t valid, double cutoff, double depthLimit,
                    const PrefixSum& prefixSum, core::TransmittanceAccumulator& acc, PacketResult& result) {
  const DF df;
  MF keep = lanesIn;
  if (cutoff > 0.0) {
    const float budget = float(depthLimit - acc.opticalDepth());
    const intptr_t last = hn::FindFirstTrue(df, hn::And(lanesIn, prefixSum(tau) > hn::Set(df, budget)));
    if (last >= 0) {
      keep = hn::And(lanesIn, hn::FirstN(df, std::size_t(last) + 1));
      result.samples -= valid - 1 - std::size_t(last);
      result.terminatedEarly = true;
    }
  }
  alignas(64) float kept[kMaxLanes];
  hn::Store(hn::IfThenElseZero(keep, tau), df, kept);
  double depth = 0.0;
  for (std::size_t l = 0; l < hn::Lanes(df); ++l) depth += double(kept[l]);
  acc.addOpticalDepth(depth);
  return result.terminatedEarly;
}

/// Index k of the first grid point phaseOrigin + k step strictly after tNear, as core::march
/// finds it (a margin below the quotient's rounding, then up).
std::int64_t firstGridIndexAfterNear(const PacketInterval& in) {
  std::int64_t k = std::int64_t(std::floor((in.tNear - in.phaseOrigin) / in.step)) - 2;
  while (in.phaseOrigin + double(k) * in.step <= in.tNear) ++k;
  return k;
}

/// The linear-span rule's positions after tNear (core::march): the grid points strictly
/// inside (tNear, tFar), then tFar itself.
struct LinearGridPoints {
  explicit LinearGridPoints(const PacketInterval& in) : in(in), k(firstGridIndexAfterNear(in)) {}
  /// The next position; `last` becomes true with tFar.
  double next(bool& last) {
    const double v = in.phaseOrigin + double(k) * in.step;
    if (v >= in.tFar) {
      last = true;
      return in.tFar;
    }
    ++k;
    return v;
  }
  const PacketInterval& in;
  std::int64_t k;  ///< the next grid point's index
};

/// The Riemann rule's grid points (core::march with settings.riemann): phaseOrigin + k step
/// for k from the first point past tNear, up to tFar, W per packet.
struct RiemannPoints {
  explicit RiemannPoints(const PacketInterval& in) : in(in), k(firstGridIndexAfterNear(in)) {}
  /// The next points' t (at most `lanes`, none past tFar) into `t`; returns how many.
  std::size_t next(std::size_t lanes, double* t) {
    std::size_t valid = 0;
    for (; valid < lanes; ++valid, ++k) {
      const double v = in.phaseOrigin + double(k) * in.step;
      if (v > in.tFar) break;
      t[valid] = v;
    }
    return valid;
  }
  const PacketInterval& in;
  std::int64_t k;
};

/// A shadow ray under the Riemann rule (core::march with settings.riemann, optical depth
/// alone): the grid points in (tNear, tFar], each held over one whole step (tau = kappa step;
/// negative and NaN extinction absorb nothing), W points per packet, their depth summed in
/// double; the march stops after the first point whose depth passes -ln(cutoff), where the
/// scalar march stops sampling.
PacketResult marchRiemannDepth(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                               core::TransmittanceAccumulator& acc) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  const BrickLanesSetup s = brickLanesSetup(bv);
  const PrefixSum prefixSum;
  PacketResult result;
  LanePoints points;
  alignas(64) double tLane[kMaxLanes];
  const VF stepLanes = hn::Set(df, float(in.step));
  // -double(float(ln cutoff)), as marchPacketsOf's budget: the same bits.
  const double depthLimit = in.cutoff > 0.0 ? -double(in.logCutoff) : std::numeric_limits<double>::infinity();
  RiemannPoints grid(in);
  for (;;) {
    const std::size_t valid = grid.next(lanes, tLane);
    if (valid == 0) return result;
    points.placeLanes(in, tLane, valid);
    VF u[3];
    VI c[3];
    points.load(u, c);
    const VF kappa = classify(optics, trilinear(s, c, u)).kappa;
    const MF inPacket = hn::FirstN(df, valid);
    const VF tau = hn::IfThenElseZero(hn::And(inPacket, kappa > hn::Zero(df)), kappa * stepLanes);
    result.samples += valid;
    if (addPacketDepth(tau, inPacket, valid, in.cutoff, depthLimit, prefixSum, acc, result) || valid < lanes)
      return result;
  }
}

/// A primary ray under the Riemann rule (core::march with settings.riemann into a FrontToBack):
/// the grid points in (tNear, tFar], each held over one whole step, as FrontToBack::composite
/// composites it (tau = kappa step, negative and NaN extinction absorbing nothing, opacity
/// -expm1(-tau), colour c opacity T), W points per packet: T in front of each lane from the
/// exclusive prefix sum of tau (so an opaque lane's +inf stops only the lanes behind it), the
/// packet's colour summed in float and its optical depth in double; termination after the
/// first lane whose T falls below the cut-off, where the scalar march stops.
template <bool kLit>
PacketResult marchRiemannColour(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                                core::FrontToBack& acc, const PacketLighting* lighting) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  const BrickLanesSetup s = brickLanesSetup(bv);
  const PrefixSum prefixSum;
  PacketResult result;
  LanePoints points;
  alignas(64) double tLane[kMaxLanes];
  LitLanesSetup lit;
  if constexpr (kLit) lit = litSetup(*lighting);
  (void)lighting;
  MF shadedLanes = hn::FirstN(df, 0);
  const auto moveUp = laneMoveDown(1);
  const MF firstLane = hn::FirstN(df, 1);
  const VF stepLanes = hn::Set(df, float(in.step));
  const float logCutoff = in.cutoff > 0.0 ? in.logCutoff : -std::numeric_limits<float>::infinity();
  RiemannPoints grid(in);
  for (;;) {
    const std::size_t valid = grid.next(lanes, tLane);
    if (valid == 0) return result;
    points.placeLanes(in, tLane, valid);
    VF u[3];
    VI c[3];
    points.load(u, c);
    SampleLanes b;
    if constexpr (kLit) b = litSample(s, optics, lit, c, u, tLane, valid, shadedLanes);
    else b = classify(optics, trilinear(s, c, u));
    const MF inPacket = hn::FirstN(df, valid);
    const VF tau = hn::IfThenElseZero(hn::And(inPacket, b.kappa > hn::Zero(df)), b.kappa * stepLanes);
    result.samples += valid;
    const VF inclusive = prefixSum(tau);
    MF keep = inPacket;
    const float budget = float(acc.logTransparency()) - logCutoff;
    const intptr_t last = hn::FindFirstTrue(df, hn::And(inPacket, inclusive > hn::Set(df, budget)));
    std::size_t taken = valid;
    if (last >= 0) {
      taken = std::size_t(last) + 1;
      keep = hn::FirstN(df, taken);
      result.samples -= valid - taken;
      result.terminatedEarly = true;
    }
    if constexpr (kLit) result.shaded += hn::CountTrue(df, hn::And(shadedLanes, hn::FirstN(df, taken)));
    const VF exclusive = hn::IfThenElseZero(hn::Not(firstLane), hn::TableLookupLanes(inclusive, moveUp));
    const VF weight = hn::IfThenElseZero(keep, hn::Neg(hn::Expm1(df, hn::Neg(tau))) * hn::Exp(df, hn::Neg(exclusive)));
    const auto channel = [&](VF colour) { return double(hn::GetLane(hn::SumOfLanes(df, colour * weight))); };
    alignas(64) float keptDepth[kMaxLanes];
    hn::Store(hn::IfThenElseZero(keep, tau), df, keptDepth);
    double depth = 0.0;
    for (std::size_t l = 0; l < lanes; ++l) depth += double(keptDepth[l]);
    acc.compositeSegmentLog(DVec3(channel(b.red), channel(b.green), channel(b.blue)), -depth);
    if (result.terminatedEarly || valid < lanes) return result;
  }
}

/// The W spans [a_i, b_i] (lengths `length`, the first `valid` lanes) composited front to back
/// into `acc` by FrontToBack::compositeLinearSpan's model: tau <= 2 as one 3-node
/// Gauss-Legendre part per span with weights normalised to 1 - exp(-tau), the packet's T by a
/// prefix sum of tau and its colour summed in float, its optical depth in double; a packet
/// with a dense span (tau > 2, inf, NaN) span by span in double. Stops after the first span
/// whose T falls below `cutoff` (then `terminated`); returns the spans composited.
std::size_t compositeLinearSpans(const SampleLanes& a, const SampleLanes& b, const float* length, std::size_t valid,
                                 double cutoff, float logCutoff, const PrefixSum& prefixSum, core::FrontToBack& acc,
                                 bool& terminated) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  constexpr float kNode = 0.7745966692414834f;  // sqrt(3/5), the Gauss-Legendre nodes
  constexpr float kX[3] = {0.5f * (1.0f - kNode), 0.5f, 0.5f * (1.0f + kNode)};
  constexpr float kW[3] = {5.0f / 18.0f, 8.0f / 18.0f, 5.0f / 18.0f};
  const VF ka = a.kappa, ra = a.red, ga = a.green, ba = a.blue;
  const MF inPacket = hn::FirstN(df, valid);
  const VF d = hn::Load(df, length);
  VF tau = hn::Set(df, 0.5f) * (ka + b.kappa) * d;
  const MF dense = hn::And(inPacket, hn::Not(tau <= hn::Set(df, 2.0f)));  // also inf, NaN
  if (!hn::AllFalse(df, dense)) {
    // Dense spans: compositeLinearSpan in double, span by span (the scalar kernel's model
    // and termination), on the same float samples.
    alignas(64) float front[4][kMaxLanes], back[4][kMaxLanes];
    hn::Store(ka, df, front[0]);
    hn::Store(ra, df, front[1]);
    hn::Store(ga, df, front[2]);
    hn::Store(ba, df, front[3]);
    hn::Store(b.kappa, df, back[0]);
    hn::Store(b.red, df, back[1]);
    hn::Store(b.green, df, back[2]);
    hn::Store(b.blue, df, back[3]);
    for (std::size_t l = 0; l < valid; ++l) {
      core::OpticalSample sa, sb;
      sa.extinction = front[0][l];
      sa.color = Vec3(front[1][l], front[2][l], front[3][l]);
      sb.extinction = back[0][l];
      sb.color = Vec3(back[1][l], back[2][l], back[3][l]);
      acc.compositeLinearSpan(sa, sb, double(length[l]));
      if (acc.transparencyBelow(cutoff)) {
        terminated = true;
        return l + 1;
      }
    }
    return valid;
  }
  // tau <= 2: lanes beyond the packet contribute nothing.
  tau = hn::IfThenElseZero(inPacket, tau);
  const VF k0 = ka * d, dk = (b.kappa - ka) * d;
  VF ia = hn::Zero(df), ib = hn::Zero(df);
  for (int n = 0; n < 3; ++n) {
    const VF x = hn::Set(df, kX[n]);
    const VF t = hn::Exp(df, hn::Neg(x * hn::MulAdd(hn::Set(df, 0.5f) * dk, x, k0)));
    ia = hn::MulAdd(hn::Set(df, kW[n] * (1.0f - kX[n])), t, ia);
    ib = hn::MulAdd(hn::Set(df, kW[n] * kX[n]), t, ib);
  }
  const VF wa = ka * ia, wb = b.kappa * ib;
  const VF sum = wa + wb;
  const VF opacity = hn::Neg(hn::Expm1(df, hn::Neg(tau)));
  const MF absorbs = hn::And(inPacket, sum > hn::Zero(df));
  const VF norm = hn::IfThenElseZero(absorbs, opacity / hn::IfThenElse(absorbs, sum, hn::Set(df, 1.0f)));
  const VF na = wa * norm, nb = wb * norm;
  const VF inclusive = prefixSum(tau);
  MF keep = inPacket;
  std::size_t taken = valid;
  // Early termination after the first span whose T falls below the cut-off:
  // T exp(-S_i) < cutoff <=> S_i > ln T - ln cutoff.
  const float budget = float(acc.logTransparency()) - logCutoff;
  const intptr_t last = hn::FindFirstTrue(df, hn::And(inPacket, inclusive > hn::Set(df, budget)));
  if (last >= 0) {
    taken = std::size_t(last) + 1;
    keep = hn::FirstN(df, taken);
    terminated = true;
  }
  const VF inFront = hn::IfThenElseZero(keep, hn::Exp(df, hn::Neg(inclusive - tau)));
  const VF kept = hn::IfThenElseZero(keep, tau);
  const auto channel = [&](VF ca, VF cb) {
    return double(hn::GetLane(hn::SumOfLanes(df, hn::MulAdd(ca, na, cb * nb) * inFront)));
  };
  // The packet's optical depth summed in double (ln T of a long ray stays exact to the
  // spans' own float rounding, whatever the grouping).
  alignas(64) float keptDepth[kMaxLanes];
  hn::Store(kept, df, keptDepth);
  double depth = 0.0;
  for (std::size_t l = 0; l < lanes; ++l) depth += double(keptDepth[l]);
  acc.compositeSegmentLog(DVec3(channel(ra, b.red), channel(ga, b.green), channel(ba, b.blue)), -depth);
  return taken;
}

template <bool kLit, class Accumulator>
PacketResult marchPacketsOf(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                            Accumulator& acc, const PacketLighting* lighting) {
  constexpr bool kDepthOnly = std::is_same_v<Accumulator, core::TransmittanceAccumulator>;
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  PacketResult result;
  const PrefixSum prefixSum;

  const BrickLanesSetup s = brickLanesSetup(bv);

  LanePoints points;
  alignas(64) double tLane[kMaxLanes];  // the lanes' positions (and the lit kernel's light queries)
  LitLanesSetup lit;
  if constexpr (kLit) lit = litSetup(*lighting);
  (void)lighting;
  // The lanes of the latest packet that were lit; counted up to the last span composited.
  MF shadedLanes = hn::FirstN(df, 0);
  const auto countShaded = [&](std::size_t taken) {
    if constexpr (kLit) result.shaded += hn::CountTrue(df, hn::And(shadedLanes, hn::FirstN(df, taken)));
    (void)taken;
  };
  const auto sampleLanes = [&](std::size_t valid) {
    VF u[3];
    VI c[3];
    points.load(u, c);
    if constexpr (kLit) return litSample(s, optics, lit, c, u, tLane, valid, shadedLanes);
    (void)valid;
    return classify(optics, trilinear(s, c, u));
  };

  // Lane moves: the front sample of span i is the back sample of span i - 1, and lane 0's
  // is the previous packet's last (a broadcast of its last lane).
  const auto moveUp = laneMoveDown(1);
  const auto broadcastLast = laneBroadcastLast();
  const MF firstLane = hn::FirstN(df, 1);
  const auto frontOf = [&](VF back, VF previousBack) {
    return hn::IfThenElse(firstLane, hn::TableLookupLanes(previousBack, broadcastLast),
                          hn::TableLookupLanes(back, moveUp));
  };

  // The sample at tNear is the first packet's lane 0, where no span ends (length 0); the
  // grid points after it fill that packet's other lanes, so a short interval (a shadow ray,
  // a thin box) does not spend a whole packet on its front sample.
  tLane[0] = in.tNear;
  std::size_t first = 1;  // lanes of the packet already placed
  alignas(64) float length[kMaxLanes];
  length[0] = 0.0f;
  SampleLanes previousBack{hn::Zero(df), hn::Zero(df), hn::Zero(df), hn::Zero(df)};

  // Grid points strictly inside (tNear, tFar), as core::march computes them, then tFar.
  const double step = in.step;
  LinearGridPoints grid(in);
  std::int64_t& k = grid.k;
  const float logCutoff = in.cutoff > 0.0 ? in.logCutoff : -std::numeric_limits<float>::infinity();
  double previous = in.tNear;
  bool done = false;

  while (!done) {
    // Positions of this packet's back samples (each span's far end).
    std::size_t valid = first;
    const std::int64_t fill = std::int64_t(lanes - first);
    if (in.phaseOrigin + double(k + fill - 1) * step < in.tFar) {
      // A full packet of grid points (the common case): no per-lane test.
      for (std::size_t l = first; l < lanes; ++l) {
        const std::int64_t g = k + std::int64_t(l - first);
        const double v = in.phaseOrigin + double(g) * step;
        tLane[l] = v;
        length[l] = float(v - (l == first ? previous : in.phaseOrigin + double(g - 1) * step));
      }
      valid = lanes;
      k += fill;
      previous = in.phaseOrigin + double(k - 1) * step;
    } else {
      for (; valid < lanes; ++valid) {
        const double v = grid.next(done);
        tLane[valid] = v;
        length[valid] = float(v - previous);
        previous = v;
        if (done) {
          ++valid;
          break;
        }
      }
      for (std::size_t l = valid; l < lanes; ++l) length[l] = 0.0f;
    }
    points.placeLanes(in, tLane, valid);
    const SampleLanes b = sampleLanes(valid);
    result.samples += valid;
    // Front samples: the lane before; lane 0's is the previous packet's last, and in the
    // first packet lane 0 itself (tNear: a span of length 0).
    const bool firstPacket = first == 1;
    first = 0;
    const auto front = [&](VF back, VF previousLanes) {
      return firstPacket ? hn::TableLookupLanes(back, moveUp) : frontOf(back, previousLanes);
    };
    if constexpr (kDepthOnly) {
      // A shadow ray: TransmittanceAccumulator::compositeLinearSpan per span (negative and
      // NaN extinction absorb nothing, an empty span nothing), its termination after the
      // first span whose depth passes -ln(cutoff); +inf passes through the sums.
      const VF zero = hn::Zero(df);
      const VF ka = front(b.kappa, previousBack.kappa);
      previousBack = b;
      const VF d = hn::Load(df, length);
      const MF spans = hn::And(hn::FirstN(df, valid), d > zero);
      const VF tau = hn::IfThenElseZero(
          spans, hn::Set(df, 0.5f) * (hn::IfThenElseZero(ka > zero, ka) + hn::IfThenElseZero(b.kappa > zero, b.kappa)) * d);
      if (addPacketDepth(tau, spans, valid, in.cutoff, -double(logCutoff), prefixSum, acc, result)) return result;
      continue;
    } else {
      SampleLanes a;
      a.kappa = front(b.kappa, previousBack.kappa);
      a.red = front(b.red, previousBack.red);
      a.green = front(b.green, previousBack.green);
      a.blue = front(b.blue, previousBack.blue);
      previousBack = b;
      bool terminated = false;
      const std::size_t taken = compositeLinearSpans(a, b, length, valid, in.cutoff, logCutoff, prefixSum, acc, terminated);
      countShaded(taken);
      if (terminated) {
        result.samples -= valid - taken;  // the scalar march stops sampling after the last span taken
        result.terminatedEarly = true;
        return result;
      }
    }
  }
  return result;
}

/// Samples the optics at the `n` positions `t` (world units along the ray), W per packet,
/// into out[0..3][i]: extinction, red, green, blue.
void sampleOptics(const BrickLanesSetup& s, const PacketOptics& optics, const PacketInterval& in, const double* t,
                  std::size_t n, float* const out[4]) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  LanePoints points;
  alignas(64) double tLane[kMaxLanes];
  for (std::size_t i = 0; i < n; i += lanes) {
    const std::size_t valid = std::min(lanes, n - i);
    std::copy(t + i, t + i + valid, tLane);
    points.placeLanes(in, tLane, valid);
    VF u[3];
    VI c[3];
    points.load(u, c);
    const SampleLanes b = classify(optics, trilinear(s, c, u));
    alignas(64) float lanesOut[4][kMaxLanes];
    hn::Store(b.kappa, df, lanesOut[0]);
    hn::Store(b.red, df, lanesOut[1]);
    hn::Store(b.green, df, lanesOut[2]);
    hn::Store(b.blue, df, lanesOut[3]);
    for (int c4 = 0; c4 < 4; ++c4) std::copy(lanesOut[c4], lanesOut[c4] + valid, out[c4] + i);
  }
}

/// The largest extinction of any sample in [u, v] of the ray (VolumeIntegrator's
/// BlockSpanBound: the cells floor(p) of the span's end points and every cell between).
float spanBound(const ExtinctionBounds& bounds, const PacketInterval& in, double u, double v, bool& oneBlock) {
  IVec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double pu = in.origin[a] + u * in.direction[a];
    const double pv = in.origin[a] + v * in.direction[a];
    lo[a] = int(std::floor(std::min(pu, pv)));
    hi[a] = int(std::floor(std::max(pu, pv)));
  }
  return bounds.maxOverCells(lo, hi, oneBlock);
}

/// The batch's spans (w.spans, all pending) refined by the error-controlled rule
/// (core::detail::marchSpanEstimated) level by level, `front` the transparency in front of
/// every one of them (an upper bound: T at the batch's start). All midpoints of a level are
/// sampled together, W per packet. On return each span is a leaf or has its two halves.
void refineSpans(const BrickLanesSetup& s, const PacketOptics& optics, const PacketInterval& in,
                 const PacketEstimate& est, double front, EstimatedMarchScratch::Lists& w, PacketResult& result) {
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  w.pending.clear();
  for (std::size_t i = 0; i < w.spans.size(); ++i) w.pending.push_back(std::int32_t(i));
  while (!w.pending.empty()) {
    w.midT.clear();
    w.needsMid.clear();
    for (const std::int32_t i : w.pending) {
      EstimatedSpan& sp = w.spans[std::size_t(i)];
      const double delta = sp.v - sp.u;
      const double mid = sp.u + 0.5 * delta;
      const double share = est.tolerancePerLength * delta;
      // As the scalar rule: 2 T bounds any span's error, and no sample exceeds the bound.
      if (sp.depth >= est.maxDepth || !(mid > sp.u && mid < sp.v) || !(2.0 * front > share)) continue;
      if (!sp.hasBound) {
        sp.kappaMax = spanBound(*est.bounds, in, sp.u, sp.v, sp.oneBlock);
        sp.hasBound = true;
      }
      if (2.0 * front * double(sp.kappaMax) * delta <= share) continue;
      w.needsMid.push_back(i);
      w.midT.push_back(mid);
    }
    if (w.midT.empty()) return;
    const std::size_t mids = w.midT.size();
    float* out[4];
    for (int c = 0; c < 4; ++c) {
      if (w.mid[c].size() < mids + lanes) w.mid[c].resize(mids + lanes);  // whole vectors load
      out[c] = w.mid[c].data();
    }
    sampleOptics(s, optics, in, w.midT.data(), mids, out);
    result.samples += mids;
    result.subdivisions += mids;
    // Each span's estimate (span_error.h's linearSpanError, in float) and the unseen-feature
    // check, W spans at a time: whether its halves are leaves, and where that is only
    // because the depth ran out.
    if (w.halvesAreLeaves.size() < mids + lanes) w.halvesAreLeaves.resize(mids + lanes);
    for (std::size_t m0 = 0; m0 < mids; m0 += lanes) {
      const std::size_t valid = std::min(lanes, mids - m0);
      alignas(64) float ends[8][kMaxLanes], len[kMaxLanes], bound[kMaxLanes], last[kMaxLanes];
      for (std::size_t l = valid; l < lanes; ++l) {  // lanes past the level: zeros, unused
        for (int c = 0; c < 8; ++c) ends[c][l] = 0.0f;
        len[l] = bound[l] = last[l] = 0.0f;
      }
      for (std::size_t l = 0; l < valid; ++l) {
        const EstimatedSpan& sp = w.spans[std::size_t(w.needsMid[m0 + l])];
        for (int c = 0; c < 4; ++c) {
          ends[c][l] = sp.a[c];
          ends[4 + c][l] = sp.b[c];
        }
        len[l] = float(sp.v - sp.u);
        bound[l] = sp.kappaMax;
        last[l] = sp.depth + 1 >= est.maxDepth ? 1.0f : 0.0f;
      }
      const VF zero = hn::Zero(df);
      const VF inf = hn::Set(df, std::numeric_limits<float>::infinity());
      const auto clamped = [&](VF k) { return hn::IfThenElseZero(k > zero, k); };  // NaN too
      const VF ka = clamped(hn::Load(df, ends[0])), kb = clamped(hn::Load(df, ends[4]));
      const VF km = clamped(hn::LoadU(df, w.mid[0].data() + m0));
      const VF d = hn::Load(df, len);
      const VF quarter = hn::Set(df, 0.25f) * d;
      const VF depthDifference = quarter * hn::Abs(ka + kb - hn::Set(df, 2.0f) * km);
      const VF tauHalves = quarter * (ka + hn::Set(df, 2.0f) * km + kb);
      const VF shelter = hn::Set(df, 1.0f) / (hn::Set(df, 1.0f) + hn::Max(zero, tauHalves - depthDifference));
      VF emission = zero;
      for (int c = 1; c < 4; ++c) {
        const VF ea = hn::Load(df, ends[c]) * ka, eb = hn::Load(df, ends[4 + c]) * kb;
        const VF em = hn::LoadU(df, w.mid[std::size_t(c)].data() + m0) * km;
        emission = hn::Max(emission, hn::Abs(ea + eb - hn::Set(df, 2.0f) * em));
      }
      VF error = hn::MulAdd(depthDifference, shelter, quarter * emission);
      error = hn::IfThenElse(hn::Or(hn::Eq(km, inf), hn::Eq(kb, inf)), inf, error);
      error = hn::IfThenZeroElse(hn::Eq(ka, inf), error);  // opaque at the front: both models agree
      error = hn::Set(df, float(front)) * error;
      const VF share = hn::Set(df, float(est.tolerancePerLength)) * d;
      const MF within = error <= share;
      MF unseen = hn::FirstN(df, 0);
      if (est.featureLength > 0.0)
        unseen = hn::And(d > hn::Set(df, float(est.featureLength)),
                         hn::Max(hn::Max(ka, km), kb) < hn::Set(df, float(core::detail::kUnseenFraction)) * hn::Load(df, bound));
      const MF deepest = hn::Load(df, last) > zero;
      const MF leaves = hn::Or(hn::AndNot(unseen, within), deepest);
      if (!hn::AllFalse(df, hn::And(hn::FirstN(df, valid), hn::AndNot(within, deepest)))) result.hitDepthCap = true;
      alignas(64) float leafLanes[kMaxLanes];
      hn::Store(hn::IfThenElseZero(leaves, hn::Set(df, 1.0f)), df, leafLanes);
      for (std::size_t l = 0; l < valid; ++l) w.halvesAreLeaves[m0 + l] = leafLanes[l] > 0.0f;
    }
    w.next.clear();
    w.spans.reserve(w.spans.size() + 2 * mids);  // no reallocation below: references stay valid
    for (std::size_t m = 0; m < mids; ++m) {
      const std::int32_t i = w.needsMid[m];
      const std::int32_t firstIndex = std::int32_t(w.spans.size());
      w.spans.resize(w.spans.size() + 2);  // EstimatedSpan is trivial: nothing is zeroed
      EstimatedSpan& sp = w.spans[std::size_t(i)];
      EstimatedSpan& first = w.spans[std::size_t(firstIndex)];
      EstimatedSpan& second = w.spans[std::size_t(firstIndex) + 1];
      const float sm[4] = {w.mid[0][m], w.mid[1][m], w.mid[2][m], w.mid[3][m]};
      first.u = sp.u;
      first.v = second.u = w.midT[m];
      second.v = sp.v;
      for (int c = 0; c < 4; ++c) {
        first.a[c] = sp.a[c];
        first.b[c] = second.a[c] = sm[c];
        second.b[c] = sp.b[c];
      }
      first.kappaMax = second.kappaMax = sp.kappaMax;
      first.firstHalf = second.firstHalf = -1;
      first.depth = second.depth = std::int16_t(sp.depth + 1);
      first.hasBound = second.hasBound = sp.oneBlock;
      first.oneBlock = second.oneBlock = sp.oneBlock;
      sp.firstHalf = firstIndex;
      if (!w.halvesAreLeaves[m]) {
        w.next.push_back(firstIndex);
        w.next.push_back(firstIndex + 1);
      }
    }
    std::swap(w.pending, w.next);
  }
}

/// A batch of base spans ends once their optical depth (trapezoids of the base samples)
/// reaches this: T at the batch's start then bounds T in front of each of its spans within
/// a factor of about e^0.25, so dense media refine little more than the scalar rule does,
/// while a transparent ray is one batch whose every level fills whole packets.
constexpr double kBatchDepth = 0.25;

/// marchEstimatedPackets (packet_march.h): base spans (tNear, the grid points strictly
/// inside, tFar, as core::march) in batches, each refined, then its leaves composited front
/// to back, W per packet.
PacketResult marchEstimated(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                            const PacketEstimate& est, core::FrontToBack& acc, EstimatedMarchScratch& scratch) {
  EstimatedMarchScratch::Lists& w = *scratch.lists;
  const DF df;
  const std::size_t lanes = hn::Lanes(df);
  const BrickLanesSetup s = brickLanesSetup(bv);
  const PrefixSum prefixSum;
  PacketResult result;
  const float logCutoff = in.cutoff > 0.0 ? in.logCutoff : -std::numeric_limits<float>::infinity();

  LinearGridPoints grid(in);
  // Base positions, sampled W at a time: base[0] is the front of the next span, base[1 ..
  // sampled] the positions after it; `next` the first not yet taken into a batch. The first
  // packet holds tNear and the W - 1 positions after it (a short ray is one packet).
  double base[kMaxLanes + 1];
  alignas(64) float baseOptics[4][kMaxLanes + 1];
  base[0] = in.tNear;
  std::size_t sampled = 0, next = 1;
  bool frontSampled = false;
  bool lastSampled = false;  // tFar is among the positions sampled
  alignas(64) float fa[4][kMaxLanes], fb[4][kMaxLanes], length[kMaxLanes];
  while (!(lastSampled && next > sampled)) {
    // One batch: base spans until their depth reaches kBatchDepth or the interval ends.
    w.spans.clear();
    double batchDepth = 0.0;
    while (batchDepth < kBatchDepth && !(lastSampled && next > sampled)) {
      if (next > sampled) {  // the next positions, after the last one taken
        if (frontSampled) {
          base[0] = base[sampled];
          for (int c = 0; c < 4; ++c) baseOptics[c][0] = baseOptics[c][sampled];
        }
        const std::size_t room = frontSampled ? lanes : lanes - 1;
        std::size_t n = 0;
        while (n < room && !lastSampled) base[1 + n++] = grid.next(lastSampled);
        const std::size_t from = frontSampled ? 1 : 0;
        float* out[4] = {&baseOptics[0][from], &baseOptics[1][from], &baseOptics[2][from], &baseOptics[3][from]};
        sampleOptics(s, optics, in, base + from, n + 1 - from, out);
        result.samples += n + 1 - from;
        frontSampled = true;
        sampled = n;
        next = 1;
      }
      EstimatedSpan sp;
      sp.u = base[next - 1];
      sp.v = base[next];
      for (int c = 0; c < 4; ++c) {
        sp.a[c] = baseOptics[c][next - 1];
        sp.b[c] = baseOptics[c][next];
      }
      sp.kappaMax = std::numeric_limits<float>::infinity();
      sp.firstHalf = -1;
      sp.depth = 0;
      sp.hasBound = sp.oneBlock = false;
      w.spans.push_back(sp);
      ++next;
      const double ka = std::max(0.0f, sp.a[0]), kb = std::max(0.0f, sp.b[0]);
      batchDepth += 0.5 * (ka + kb) * (sp.v - sp.u);  // +inf ends the batch; NaN does not
    }
    const std::int32_t baseSpans = std::int32_t(w.spans.size());
    if (std::size_t(baseSpans) < lanes / 2 && !(lastSampled && next > sampled)) {
      // Dense matter: no level of so short a batch fills a packet; the scalar rule (exact T
      // in front, a sample at a time) does the rest, from the base samples already taken.
      result.resumeAt = w.spans.front().u;
      scratch.handedBackT.clear();
      scratch.handedBack.clear();
      const auto handBack = [&](double t, const float o[4]) {
        core::OpticalSample sample;
        sample.extinction = o[0];
        sample.color = Vec3(o[1], o[2], o[3]);
        scratch.handedBackT.push_back(t);
        scratch.handedBack.push_back(sample);
      };
      handBack(w.spans.front().u, w.spans.front().a);
      for (const EstimatedSpan& sp : w.spans) handBack(sp.v, sp.b);
      for (std::size_t i = next; i <= sampled; ++i) {
        const float o[4] = {baseOptics[0][i], baseOptics[1][i], baseOptics[2][i], baseOptics[3][i]};
        handBack(base[i], o);
      }
      return result;
    }
    refineSpans(s, optics, in, est, acc.transparency(), w, result);

    // The leaves in order (depth first through the halves), W per packet.
    std::size_t filled = 0;
    const auto flush = [&]() {
      for (std::size_t l = filled; l < lanes; ++l) {
        for (int c = 0; c < 4; ++c) fa[c][l] = fb[c][l] = 0.0f;
        length[l] = 0.0f;
      }
      const SampleLanes a{hn::Load(df, fa[0]), hn::Load(df, fa[1]), hn::Load(df, fa[2]), hn::Load(df, fa[3])};
      const SampleLanes b{hn::Load(df, fb[0]), hn::Load(df, fb[1]), hn::Load(df, fb[2]), hn::Load(df, fb[3])};
      bool terminated = false;
      compositeLinearSpans(a, b, length, filled, in.cutoff, logCutoff, prefixSum, acc, terminated);
      filled = 0;
      return terminated;
    };
    w.stack.clear();
    for (std::int32_t i = baseSpans - 1; i >= 0; --i) w.stack.push_back(i);
    while (!w.stack.empty()) {
      const EstimatedSpan& sp = w.spans[std::size_t(w.stack.back())];
      w.stack.pop_back();
      if (sp.firstHalf >= 0) {
        w.stack.push_back(sp.firstHalf + 1);
        w.stack.push_back(sp.firstHalf);
        continue;
      }
      for (int c = 0; c < 4; ++c) {
        fa[c][filled] = sp.a[c];
        fb[c][filled] = sp.b[c];
      }
      length[filled] = float(sp.v - sp.u);
      if (++filled == lanes && flush()) {
        result.terminatedEarly = true;
        return result;
      }
    }
    if (filled > 0 && flush()) {
      result.terminatedEarly = true;
      return result;
    }
  }
  return result;
}

PacketResult MarchEstimatedImpl(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                                const PacketEstimate& est, core::FrontToBack& acc, EstimatedMarchScratch& scratch) {
  return marchEstimated(bv, optics, in, est, acc, scratch);
}

PacketResult MarchPacketsImpl(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                              core::FrontToBack& acc, const PacketLighting* lighting) {
  if (in.riemann)
    return lighting ? marchRiemannColour<true>(bv, optics, in, acc, lighting)
                    : marchRiemannColour<false>(bv, optics, in, acc, nullptr);
  if (lighting) return marchPacketsOf<true>(bv, optics, in, acc, lighting);
  return marchPacketsOf<false>(bv, optics, in, acc, nullptr);
}

PacketResult MarchDepthPacketsImpl(const BrickView& bv, const PacketOptics& optics, const PacketInterval& in,
                                   core::TransmittanceAccumulator& acc) {
  if (in.riemann) return marchRiemannDepth(bv, optics, in, acc);
  return marchPacketsOf<false>(bv, optics, in, acc, nullptr);
}

const char* TargetNameImpl() { return hwy::TargetName(HWY_TARGET); }
int LanesImpl() { return int(hn::Lanes(DF())); }

}  // namespace HWY_NAMESPACE
}  // namespace volume
}  // namespace mfrt
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace mfrt::volume {
HWY_EXPORT(MarchPacketsImpl);
HWY_EXPORT(MarchDepthPacketsImpl);
HWY_EXPORT(MarchEstimatedImpl);
HWY_EXPORT(TargetNameImpl);
HWY_EXPORT(LanesImpl);

PacketResult marchPackets(const BrickView& bricks, const PacketOptics& optics,
                          const PacketInterval& interval, core::FrontToBack& acc,
                          const PacketLighting* lighting) {
  return HWY_DYNAMIC_DISPATCH(MarchPacketsImpl)(bricks, optics, interval, acc, lighting);
}

PacketResult marchPackets(const BrickView& bricks, const PacketOptics& optics,
                          const PacketInterval& interval, core::TransmittanceAccumulator& acc) {
  return HWY_DYNAMIC_DISPATCH(MarchDepthPacketsImpl)(bricks, optics, interval, acc);
}

PacketResult marchEstimatedPackets(const BrickView& bricks, const PacketOptics& optics,
                                   const PacketInterval& interval, const PacketEstimate& estimate,
                                   core::FrontToBack& acc, EstimatedMarchScratch& scratch) {
  return HWY_DYNAMIC_DISPATCH(MarchEstimatedImpl)(bricks, optics, interval, estimate, acc, scratch);
}

bool packetMarchApplies(const PacketInterval& in, double indexExtent, std::int64_t maxSamples) {
  if (!(in.tNear < in.tFar) || !std::isfinite(in.tNear) || !std::isfinite(in.tFar)) return false;
  if (!(in.step > 0.0) || !std::isfinite(in.step)) return false;
  // Positions strictly increase when the step is far above the resolution of t there.
  const double reach = std::max({std::abs(in.tNear), std::abs(in.tFar), std::abs(in.phaseOrigin)});
  if (!(in.step > reach * 0x1p-40)) return false;
  const double samples = (in.tFar - in.tNear) / in.step + 3.0;
  if (!(samples < double(maxSamples)) || samples > 0x1p52) return false;
  // Cells (and block table offsets) in int32 along the whole interval.
  for (int a = 0; a < 3; ++a) {
    const double p0 = in.origin[a] + in.tNear * in.direction[a];
    const double p1 = in.origin[a] + in.tFar * in.direction[a];
    if (!(std::abs(p0) < 0x1p30 && std::abs(p1) < 0x1p30)) return false;
  }
  return indexExtent < 0x1p30;
}

int packetLanes() { return HWY_DYNAMIC_DISPATCH(LanesImpl)(); }
const char* packetTarget() { return HWY_DYNAMIC_DISPATCH(TargetNameImpl)(); }
}  // namespace mfrt::volume
#endif
