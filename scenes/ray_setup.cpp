// See ray_setup.h.
#include "scenes/ray_setup.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "accel/region_scene.h"
#include "accel/surface_scene.h"

namespace mfrt::scenes {

core::Interval clipRange(const core::Ray& ray, const std::vector<ClipPlane>& planes) {
  core::Interval keep{0.0, std::numeric_limits<double>::infinity()};
  for (const ClipPlane& p : planes) {
    // s(t) = dot(o - point, n) + t dot(d, n); keep s >= 0.
    const double s0 = glm::dot(ray.origin - p.point, p.normal);
    const double dn = glm::dot(ray.direction, p.normal);
    if (dn == 0.0) {
      if (s0 < 0.0) return core::Interval{};
      continue;
    }
    const double t = -s0 / dn;
    if (dn > 0.0) keep.tNear = std::max(keep.tNear, t);
    else keep.tFar = std::min(keep.tFar, t);
  }
  return keep;
}

RaySetup::RaySetup(const Scene& scene, const accel::RegionScene* regions,
                   const accel::SurfaceScene* clipSurfaces, double step, double surfaceEpsilon)
    : m_scene(&scene), m_regions(regions), m_clipSurfaces(clipSurfaces), m_step(step),
      m_surfaceEpsilon(surfaceEpsilon) {}

bool RaySetup::clips() const { return !m_scene->clipPlanes.empty() || m_clipSurfaces; }

// Widening makes every interval end a grid point (or tLo / tHi), so the marcher takes the
// same samples however space was split (skipping on or off, boxes merged or not): the
// skipped stretches hold zero opacity, and compositing zero opacity changes nothing, bit for
// bit. Clipping comes last, so the integral stops exactly at a plane.
void RaySetup::intervals(const core::Ray& ray, double tLo, double tHi,
                         std::vector<core::Interval>& out, RaySetupScratch& scratch) const {
  intervals(ray, tLo, tHi, m_step, out, scratch);
}

void RaySetup::intervals(const core::Ray& ray, double tLo, double tHi, double step,
                         std::vector<core::Interval>& out, RaySetupScratch& scratch) const {
  m_regions->intervals(ray, tLo, tHi, out);
  if (out.empty()) return;
  if (m_scene->integrator.emptySpaceSkipping == EmptySpaceSkipping::Off)
    out.assign(1, core::Interval{tLo, out.back().tFar});
  std::size_t w = 0;
  for (std::size_t r = 0; r < out.size(); ++r) {
    core::Interval iv{std::max(tLo, std::floor(out[r].tNear / step) * step),
                      std::min(tHi, std::ceil(out[r].tFar / step) * step)};
    if (w > 0 && iv.tNear <= out[w - 1].tFar)
      out[w - 1].tFar = std::max(out[w - 1].tFar, iv.tFar);
    else
      out[w++] = iv;
  }
  out.resize(w);
  if (clips()) clip(ray, out, scratch);
}

void RaySetup::occupied(const core::Ray& ray, double tLo, double tHi,
                        std::vector<core::Interval>& out, RaySetupScratch& scratch) const {
  m_regions->intervals(ray, tLo, tHi, out);
  if (clips()) clip(ray, out, scratch);
}

void RaySetup::clip(const core::Ray& ray, std::vector<core::Interval>& out,
                    RaySetupScratch& scratch) const {
  const core::Interval keep = clipRange(ray, m_scene->clipPlanes);
  std::size_t w = 0;
  for (const core::Interval& iv : out) {
    const core::Interval c{std::max(iv.tNear, keep.tNear), std::min(iv.tFar, keep.tFar)};
    if (c.tNear < c.tFar) out[w++] = c;
  }
  out.resize(w);
  if (m_clipSurfaces && !out.empty()) clipByMeshes(ray, out, scratch);
}

/// Cuts `out` to the parts inside (or outside) the closed clip meshes: every crossing along
/// the ray toggles inside/outside; the ray origin is inside when the number of crossings
/// ahead of it is odd. Cut at the exact hit distances.
void RaySetup::clipByMeshes(const core::Ray& ray, std::vector<core::Interval>& out,
                            RaySetupScratch& scratch) const {
  constexpr int kMaxCrossings = 256;
  std::array<double, kMaxCrossings> hits;
  int n = 0;
  double tMin = 0.0;
  while (n < kMaxCrossings) {
    const accel::SurfaceHit hit =
        m_clipSurfaces->intersect(ray, tMin, std::numeric_limits<double>::infinity());
    if (!hit.hit()) break;
    hits[std::size_t(n++)] = hit.t;
    tMin = hit.t + m_surfaceEpsilon;
  }
  const bool keepInside = m_scene->clipMeshes.front().keepInside;
  // Kept stretches [a, b) between crossings, in order.
  std::vector<core::Interval>& kept = scratch.kept;
  kept.clear();
  bool inside = (n % 2) == 1;
  double a = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double b = i < n ? hits[std::size_t(i)] : std::numeric_limits<double>::infinity();
    if (inside == keepInside && a < b) kept.push_back({a, b});
    inside = !inside;
    a = b;
  }
  std::vector<core::Interval>& result = scratch.result;
  result.clear();
  for (const core::Interval& iv : out)
    for (const core::Interval& k : kept) {
      const core::Interval c{std::max(iv.tNear, k.tNear), std::min(iv.tFar, k.tFar)};
      if (c.tNear < c.tFar) result.push_back(c);
    }
  out.swap(result);
}

}  // namespace mfrt::scenes
