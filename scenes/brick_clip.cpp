// See brick_clip.h.
#include "scenes/brick_clip.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "volume/volume_partition.h"

namespace mfrt::scenes {

BrickClip brickClipOf(const volume::VolumePartition& partition) {
  constexpr int kUnbounded = 1 << 30;  // core::KdBrick::kUnbounded
  const auto plane = [](int v) {
    // Voxel v's centre is index point v: the plane below it lies at v - 0.5.
    return std::abs(v) >= kUnbounded ? (v < 0 ? -INFINITY : INFINITY) : double(v) - 0.5;
  };
  BrickClip clip;
  clip.worldToIndex = glm::inverse(partition.indexToWorld);
  for (int a = 0; a < 3; ++a) {
    clip.lower[a] = plane(partition.lower[a]);
    clip.upper[a] = plane(partition.upper[a]);
  }
  return clip;
}

double gridPointFrom(double t, const core::MarchSettings& march) {
  if (!std::isfinite(t)) return t;
  return march.phaseOrigin + std::ceil((t - march.phaseOrigin) / march.step) * march.step;
}

bool brickGridRange(const core::Ray& ray, const BrickClip& brick, const core::MarchSettings& march, double& g0,
                    double& g1) {
  // The ray's stretch inside the brick: slabs in index space (t is kept by affine maps).
  const DVec3 o(brick.worldToIndex * DVec4(ray.origin, 1.0));
  const DVec3 d(brick.worldToIndex * DVec4(ray.direction, 0.0));
  double tEnter = -std::numeric_limits<double>::infinity();
  double tExit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {  // parallel to the planes: inside [lower, upper) or not at all
      if (!(o[a] >= brick.lower[a] && o[a] < brick.upper[a])) return false;
      continue;
    }
    double t0 = (brick.lower[a] - o[a]) / d[a];
    double t1 = (brick.upper[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    tEnter = std::max(tEnter, t0);
    tExit = std::min(tExit, t1);
  }
  // The marcher samples the grid k step of the ray with a unit direction (VolumeIntegrator
  // rescales each interval by |d|, which for a normalised direction is 1 give or take an ulp):
  // cut at the world t that rescales to that grid point exactly, so that the pieces' samples and
  // spans are the single march's to the bit (a cut at the world grid point missed it by an ulp).
  const double len = glm::length(ray.direction);
  const auto cutAt = [&](double t) {
    if (len == 1.0 || !(len > 0.0) || !std::isfinite(len) || !std::isfinite(t)) return gridPointFrom(t, march);
    const double g = gridPointFrom(t * len, march);
    double c = g / len;
    for (int i = 0; i < 8 && c * len != g; ++i) c = std::nextafter(c, c * len < g ? INFINITY : -INFINITY);
    return c;
  };
  g0 = cutAt(tEnter);
  g1 = cutAt(tExit);
  return g0 < g1;
}

}  // namespace mfrt::scenes
