// See light_visibility.h.
#include "scenes/light_visibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "accel/surface_scene.h"
#include "core/errors.h"
#include "core/front_to_back.h"
#include "core/parallel.h"
#include "core/ray_marcher.h"
#include "scenes/frame_setup.h"
#include "volume/volume.h"
#include "volume/volume_integrator.h"
#include "volume/volume_partition.h"

namespace mfrt::scenes {
namespace {

/// Surfaces a shadow ray passes through at most before the light counts as blocked.
constexpr int kMaxShadowLayers = 16;

double maxAbs(const DVec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

}  // namespace

double ShadowGrid::lookup(const DVec3& p) const {
  const DVec3 g = (p - DVec3(box.lower)) / spacing;
  int i[3];
  double f[3];
  for (int k = 0; k < 3; ++k) {
    const double c = std::clamp(g[k], 0.0, double(n[k] - 1));
    i[k] = std::min(int(c), n[k] - 2);
    f[k] = c - i[k];
  }
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
    sum += w * at(i[0] + dx, i[1] + dy, i[2] + dz);
  }
  return sum;
}

double volumeTransparency(const FrameSetup& frame, volume::VolumeIntegrator& shadow, const DVec3& p,
                          const DVec3& toLight, double distance,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch) {
  return volumeTransparency(frame, shadow, core::Ray{p, toLight}, 0.0, distance, intervals, scratch);
}

double volumeTransparency(const FrameSetup& frame, volume::VolumeIntegrator& shadow,
                          const core::Ray& r, double tNear, double tFar,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch) {
  frame.shadowRaySetup.occupied(r, tNear, tFar, intervals, scratch);
  core::TransmittanceAccumulator acc;  // T alone: optical depth summed, one exp per ray
  core::RayCounters counters;
  for (const core::Interval& iv : intervals) {
    shadow.integrate(r, iv, frame.shadowMarch, acc, counters);
    if (counters.terminatedEarly) return 0.0;
  }
  return acc.transparency();
}

double shadowOpticalDepth(const FrameSetup& frame, volume::VolumeIntegrator& shadow, const core::Ray& r,
                          double tNear, double tFar, const BrickClip* brick,
                          std::vector<core::Interval>& intervals, RaySetupScratch& scratch) {
  const core::MarchSettings& march = frame.shadowMarch;  // phaseOrigin 0: the grid k step from p
  double g0 = -std::numeric_limits<double>::infinity(), g1 = std::numeric_limits<double>::infinity();
  if (brick && !brickGridRange(r, *brick, march, g0, g1)) return 0.0;
  frame.shadowRaySetup.intervals(r, tNear, tFar, march.step, intervals, scratch);
  core::TransmittanceAccumulator acc;  // optical depth summed
  core::RayCounters counters;
  for (const core::Interval& iv : intervals) {
    const core::Interval cut{std::max(iv.tNear, g0), std::min(iv.tFar, g1)};
    if (!(cut.tNear < cut.tFar)) continue;
    shadow.integrate(r, cut, march, acc, counters);
    if (counters.terminatedEarly) return std::numeric_limits<double>::infinity();
  }
  return acc.opticalDepth();
}

double transparencyOfDepth(const FrameSetup& frame, double depth) {
  core::TransmittanceAccumulator acc;
  acc.addOpticalDepth(depth);
  return acc.transparencyBelow(frame.shadowMarch.terminationTransparency) ? 0.0 : acc.transparency();
}

ShadowGrid shadowGridLayout(const FrameSetup& frame) {
  const Scene& scene = frame.scene;
  const Box3 box = scene.volume->fields->worldBounds();
  const DVec3 extent = box.upper - box.lower;
  const double longest = std::max({extent.x, extent.y, extent.z});
  const int res = std::max(2, scene.shadows.fieldResolution);
  ShadowGrid f;
  f.box = box;
  for (int k = 0; k < 3; ++k) {
    f.n[k] = std::max(2, int(std::ceil(res * extent[k] / longest)) + 1);
    f.spacing[k] = extent[k] / (f.n[k] - 1);
  }
  return f;
}

std::vector<double> shadowGridDepths(const FrameSetup& frame, std::size_t light, const ShadowGrid& f,
                                     const BrickClip* brick) {
  const core::Light& l = frame.scene.lights[light];
  std::vector<double> depths(std::size_t(f.n[0]) * f.n[1] * f.n[2], 0.0);
  core::parallelForTiles(f.n[0], f.n[1] * f.n[2], 16, 0, [&](const core::TileRect& t) {
    const std::unique_ptr<volume::VolumeIntegrator> shadow = frame.makeIntegrator();
    std::vector<core::Interval> intervals;
    RaySetupScratch scratch;
    for (int yz = t.y0; yz < t.y1; ++yz)
      for (int x = t.x0; x < t.x1; ++x) {
        const int y = yz % f.n[1], z = yz / f.n[1];
        const DVec3 p = f.box.lower + DVec3(x, y, z) * f.spacing;
        DVec3 toLight;
        double d;
        l.toLight(p, toLight, d);
        depths[(std::size_t(z) * f.n[1] + y) * f.n[0] + x] =
            shadowOpticalDepth(frame, *shadow, core::Ray{p, toLight}, 0.0, d, brick, intervals, scratch);
      }
  });
  return depths;
}

std::vector<ShadowGrid> buildShadowGrids(const FrameSetup& frame) {
  const std::shared_ptr<const volume::VolumePartition> partition = volume::volumePartition();
  std::optional<BrickClip> brick;
  if (partition) brick = brickClipOf(*partition);
  std::vector<ShadowGrid> grids;
  for (std::size_t i = 0; i < frame.scene.lights.size(); ++i) {
    ShadowGrid f = shadowGridLayout(frame);
    std::vector<double> depths = shadowGridDepths(frame, i, f, brick ? &*brick : nullptr);
    // Data-parallel: each process marched its brick's piece of every ray; the pieces' depths add.
    if (partition && partition->sumDoubles) partition->sumDoubles(depths.data(), depths.size());
    f.transparency.resize(depths.size());
    for (std::size_t j = 0; j < depths.size(); ++j) f.transparency[j] = float(transparencyOfDepth(frame, depths[j]));
    grids.push_back(std::move(f));
  }
  return grids;
}

double surfaceTransparency(const FrameSetup& frame, const DVec3& p, const DVec3& toLight, double distance) {
  double t = 1.0;
  if (!frame.surfaces) return t;
  const core::Ray r{p, toLight};
  double tMin = kShadowTMin * maxAbs(p);
  for (int layer = 0; layer < kMaxShadowLayers; ++layer) {
    const accel::SurfaceHit hit = frame.surfaces->intersect(r, tMin, distance);
    if (!hit.hit()) break;
    const double opacity = frame.scene.meshes[hit.meshId].material.opacity;
    if (opacity >= 1.0 || layer + 1 == kMaxShadowLayers) return 0.0;
    t *= 1.0 - opacity;
    tMin = hit.t + frame.surfaceEpsilon;
  }
  return t;
}

LightVisibilityTracer::LightVisibilityTracer(const FrameSetup& frame) : m_frame(frame) {
  if (frame.scene.volume) m_volume = frame.makeIntegrator();
}

LightVisibilityTracer::~LightVisibilityTracer() = default;

double LightVisibilityTracer::visibility(const DVec3& p, std::size_t light, const DVec3& toLight,
                                         double distance) {
  ++m_rays;
  double t = surfaceTransparency(m_frame, p, toLight, distance);
  if (t == 0.0) return 0.0;
  if (m_volume) {
    const std::vector<ShadowGrid>& grids = m_frame.shadowGrids;
    if (grids.empty()) {
      t *= volumeTransparency(m_frame, *m_volume, p, toLight, distance, m_intervals, m_scratch);
    } else if (grids[light].contains(p)) {
      t *= grids[light].lookup(p);
    } else {
      // Outside the grid's box, marched as the grid's rays are (the same rule at the box face).
      if (volume::volumePartition())
        throw UnsupportedError("--distribute data: a lit volume sample outside the volume's box (its opacity is "
                               "not zero there) needs a shadow ray through every brick (shadows.method = field); "
                               "render with --distribute image (every rank holds the whole scene)");
      t *= transparencyOfDepth(m_frame, shadowOpticalDepth(m_frame, *m_volume, core::Ray{p, toLight}, 0.0, distance,
                                                           nullptr, m_intervals, m_scratch));
    }
  }
  return t;
}

}  // namespace mfrt::scenes
