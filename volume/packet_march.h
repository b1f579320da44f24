// The packet kernel: a whole fixed-step interval of an unlit single-field volume marched in
// SIMD packets of consecutive samples (Google Highway, the widest vector the CPU has, chosen
// at run time). Per packet of W samples: the positions, W trilinear reads from the field's
// bricks by gathers (block table, eight voxels), W table indices and their precomputed
// optics by gathers, then the W linear spans of FrontToBack::compositeLinearSpan's model
// (3-node Gauss weights normalised to 1 - exp(-tau), eq. 18 and 27) in float, and their
// front-to-back composite by a prefix sum of optical depth: the transparency in front of
// span i is T exp(-sum_{j<i} tau_j), so the W spans cost one vector exp, not W dependent
// multiplies. The packet's colour and transparency are then composited in double (the ray's
// C, T and ln T stay double, as in the scalar kernel).
//
// Same samples, spans and model as core::march<false>: only the arithmetic is float, so an
// image moves by float rounding (docs/performance.md states how far against the continuum
// reference). Spans with tau > 2 (dense, or infinite extinction) go through the scalar
// compositeLinearSpan in double, span by span, as do the early-termination semantics: the
// ray stops after the first span whose T falls below the cut-off. Deterministic: a ray's
// packets depend only on its interval, not on tiles or threads.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "core/front_to_back.h"
#include "core/light.h"
#include "core/transmittance_accumulator.h"
#include "volume/shading.h"

namespace mfrt::volume {

class ExtinctionBounds;

/// A BrickGrid's storage as raw arrays (volume/brick_grid.h documents the layout).
struct BrickView {
  const float* bricks = nullptr;        ///< 9^3 floats per brick, z fastest, then y, x
  const std::int32_t* slots = nullptr;  ///< per block: >= 0 brick index, < 0: -1 - constant
  const float* constants = nullptr;
  float background = 0.0f;
  int voxelOrigin[3] = {0, 0, 0};
  std::int64_t blocks[3] = {0, 0, 0};
  double cellLo[3] = {0, 0, 0}, cellHi[3] = {0, 0, 0};  ///< cells covered: [lo, hi)
};

/// A lookup table's value-to-index map (LookupTable::index) and the optics of each index,
/// as float arrays (structure of arrays, for gathers).
struct PacketOptics {
  double lo = 0.0, scale = 1.0, limit = 1.0;  ///< index = floor((v - lo) scale + 0.5)
  std::int32_t below = 0, above = 0;          ///< indices for x < 0 (and NaN), x >= limit
  /// Per index: extinction (kappa per world unit, may be +inf), red, green, blue.
  const float* packed = nullptr;
};

/// One interval of one ray, in the field's index space; t in world units along a unit ray.
struct PacketInterval {
  double origin[3] = {0, 0, 0};     ///< index-space point at t = 0
  double direction[3] = {0, 0, 0};  ///< index-space change per unit t
  double tNear = 0.0, tFar = 0.0;
  double step = 1.0, phaseOrigin = 0.0;
  double cutoff = 0.0;  ///< early termination once T < cutoff; 0 disables
  /// float(ln cutoff), -inf for no cut-off: given with the cut-off, so that a march takes no
  /// log of its own (shadow rays are millions of short intervals).
  float logCutoff = -std::numeric_limits<float>::infinity();
  /// The Riemann rule (MarchSettings::riemann): grid points held over whole steps.
  bool riemann = false;
};

/// The lit packet kernel's inputs: normal-weighted modulation (eq. 14-15) of each sample,
/// its normal from the gradient of the same field (the eight corners the value is read
/// from, or central differences: six more trilinear reads), the lights in float per lane.
/// Light visibility (shadows) is queried per shaded lane through `visibility`, in double, as
/// the scalar kernel does; point lights' directions and fall-off are per lane in double too.
struct PacketLighting {
  const NwmSettings* nwm = nullptr;
  const core::Light* lights = nullptr;
  std::size_t lightCount = 0;            ///< at most core::kMaxLights
  LightVisibility* visibility = nullptr; ///< null: unshadowed
  bool centralDifference = false;        ///< GradientMethod::CentralDifference, else Analytic
  double gradientFromWorld[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  ///< [j][i] = d(index_i)/d(world_j)
  double worldOrigin[3] = {0, 0, 0}, worldDirection[3] = {0, 0, 1};  ///< the unit ray, world
  /// Per table index: the straight opacity a of the entry (PacketOptics::packed has its
  /// extinction and colour).
  const float* alphas = nullptr;
  bool opacityModel = true;  ///< extinction -ln(1 - a)/opacityUnit, else a * extinctionScale
  double opacityUnit = 1.0, extinctionScale = 1.0;
};

struct PacketResult {
  std::uint64_t samples = 0;  ///< samples taken (the ends and every grid point inside)
  std::uint64_t shaded = 0;   ///< samples lit (a > 0): gradients evaluated
  std::uint64_t subdivisions = 0;  ///< spans halved (the error-controlled march)
  bool terminatedEarly = false;
  bool hitDepthCap = false;  ///< a span's estimate still exceeded its share at the deepest level
  /// marchEstimatedPackets: the interval from this grid point (or tNear) on is the scalar
  /// march's (dense matter: batches too short to fill packets); NaN: marched to the end.
  double resumeAt = std::numeric_limits<double>::quiet_NaN();
};

/// marchEstimatedPackets' working lists (spans, levels), kept between intervals so a march
/// allocates nothing once they have grown; one per thread.
class EstimatedMarchScratch {
 public:
  EstimatedMarchScratch();
  ~EstimatedMarchScratch();
  EstimatedMarchScratch(const EstimatedMarchScratch&) = delete;
  EstimatedMarchScratch& operator=(const EstimatedMarchScratch&) = delete;
  struct Lists;
  std::unique_ptr<Lists> lists;
  /// When marchEstimatedPackets hands the rest of an interval back (PacketResult::resumeAt):
  /// the base positions it had sampled from resumeAt on, in order, and their optics, for the
  /// scalar march to take instead of sampling them again.
  std::vector<double> handedBackT;
  std::vector<core::OpticalSample> handedBack;
};

/// The error-controlled rule's inputs (core::AdaptiveRule::ErrorEstimate with span bounds,
/// core/ray_marcher.h's MarchContext): halvings allowed per base span, the tolerance per
/// unit length, the feature length (0 disables the unseen-feature check) and the bounds.
struct PacketEstimate {
  int maxDepth = 0;
  double tolerancePerLength = 0.0;
  double featureLength = 0.0;
  const ExtinctionBounds* bounds = nullptr;
};

/// Marches `interval` into `acc`, unlit (lighting null) or lit. The caller guarantees what
/// the scalar march checks per position (packetMarchApplies): finite, increasing positions
/// within the sample budget.
PacketResult marchPackets(const BrickView& bricks, const PacketOptics& optics,
                          const PacketInterval& interval, core::FrontToBack& acc,
                          const PacketLighting* lighting = nullptr);

/// Marches `interval` into a shadow ray's optical depth (unlit): the same samples and the
/// trapezoid of FrontToBack's linear-span model, tau = (kappa_a + kappa_b) d / 2 per span,
/// with no exponential at all; the packet's depth is summed in double.
PacketResult marchPackets(const BrickView& bricks, const PacketOptics& optics,
                          const PacketInterval& interval, core::TransmittanceAccumulator& acc);

/// Marches `interval` into `acc` by the error-controlled rule (core::march with
/// AdaptiveRule::ErrorEstimate and block bounds), unlit, in packets: the base grid's spans W
/// at a time; then level by level, every span of the batch that the rule must look into
/// gets its midpoint, all midpoints of a level sampled together in packets, and each span
/// either becomes a leaf (its halves) or is halved again; the batch's leaves are composited
/// front to back in packets by marchPackets' linear-span model. The rule is the scalar one
/// (span_error.h's estimate, the bound's early leaf, the unseen-feature check), with one
/// difference: the transparency in front of every span of a batch is taken as T at the
/// batch's start, an upper bound, so a span refines at least where the scalar rule would
/// and the ray's estimated error stays within its tolerance. A batch ends once its base
/// spans' optical depth reaches 0.25; a batch of fewer than W/2 base spans (dense matter,
/// where no level would fill a packet) hands the rest of the interval back to the scalar
/// march with the base samples already taken (PacketResult::resumeAt,
/// EstimatedMarchScratch::handedBack). Samples are counted as taken (those of a batch past
/// an early termination too: they were paid for).
/// `scratch`: working storage, one per caller thread (an integrator's).
PacketResult marchEstimatedPackets(const BrickView& bricks, const PacketOptics& optics,
                                   const PacketInterval& interval, const PacketEstimate& estimate,
                                   core::FrontToBack& acc, EstimatedMarchScratch& scratch);

/// Whether marchPackets gives the scalar march's samples for this interval: a finite
/// interval, a step that every position resolves (so positions strictly increase), points
/// whose cells fit int32, and at most `maxSamples` samples. Otherwise use core::march.
bool packetMarchApplies(const PacketInterval& interval, double indexExtent, std::int64_t maxSamples);

/// Samples per packet on this CPU, and the instruction set chosen (for --stats and benches).
int packetLanes();
const char* packetTarget();

}  // namespace mfrt::volume
