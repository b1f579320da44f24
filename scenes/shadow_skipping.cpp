// See shadow_skipping.h.
#include "scenes/shadow_skipping.h"

#include <algorithm>
#include <random>

#include "accel/region_scene.h"
#include "core/interval.h"
#include "core/ray.h"
#include "core/ray_box.h"

namespace mfrt::scenes {
namespace {

double volumeOf(const Box3& b) {
  const DVec3 e = b.upper - b.lower;
  return e.x * e.y * e.z;
}

}  // namespace

Box3 boundingBox(const std::vector<Box3>& boxes) {
  Box3 all;
  for (const Box3& b : boxes) {
    if (b.empty()) continue;
    if (all.empty()) {
      all = b;
      continue;
    }
    all.lower = glm::min(all.lower, b.lower);
    all.upper = glm::max(all.upper, b.upper);
  }
  return all;
}

ShadowSkippingChoice chooseShadowSkipping(const accel::RegionScene& regions, const std::vector<Box3>& occupied,
                                          const std::vector<core::Light>& lights, double step) {
  ShadowSkippingChoice c;
  const Box3 all = boundingBox(occupied);
  if (all.empty() || lights.empty() || occupied.size() < 2) return c;  // one box: the query is the slab test
  std::vector<double> weights;
  for (const Box3& b : occupied) weights.push_back(b.empty() ? 0.0 : volumeOf(b));
  std::mt19937_64 random(20261225);  // fixed: the same pilots, so the same choice, every run
  std::discrete_distribution<std::size_t> pickBox(weights.begin(), weights.end());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<core::Interval> pieces;
  double saved = 0.0;
  int rays = 0;
  for (int i = 0; i < kPilotShadowRays; ++i) {
    const Box3& b = occupied[pickBox(random)];
    const DVec3 f(unit(random), unit(random), unit(random));
    const DVec3 p = b.lower + f * (b.upper - b.lower);
    for (const core::Light& light : lights) {
      core::Ray ray{p, DVec3(0.0)};
      double distance;
      light.toLight(p, ray.direction, distance);
      const double chord = core::intersectBox(ray, all, 0.0, distance).length();
      regions.intervals(ray, 0.0, distance, pieces);
      double inside = 0.0;
      for (const core::Interval& iv : pieces) inside += iv.length();
      saved += std::max(0.0, chord - inside) / step;
      ++rays;
    }
  }
  c.expectedSavedSamples = saved / rays;
  c.boxes = c.expectedSavedSamples > kBoxQueryCostInSamples;
  return c;
}

}  // namespace mfrt::scenes
