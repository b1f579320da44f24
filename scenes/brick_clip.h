// Data-parallel rendering (tools/mpi_render.h, docs/distributed.md): the part of the volume's
// index space one rank marches, and where a ray's samples on a march's global step lattice
// enter and leave it. Shared by the primary rays (RayTracer::traceBrick) and the shadow grid's
// rays (scenes/light_visibility.h), so that both cut their rays at the same kind of grid point.
#pragma once

#include "core/math.h"
#include "core/ray.h"
#include "core/ray_marcher.h"

namespace mfrt::volume {
struct VolumePartition;
}

namespace mfrt::scenes {

/// A brick of core/kd_decomposition.h as the planes between voxels.
struct BrickClip {
  DVec3 lower{-1e300}, upper{1e300};  ///< index space; +-infinity on unbounded sides
  DMat4 worldToIndex{1.0};            ///< the volume's world-to-index transform, column vectors
};

/// The brick of this process's volume partition: voxels [lower, upper) as the planes
/// lower - 0.5 and upper - 0.5 (voxel v's centre is index point v), infinite on unbounded sides.
BrickClip brickClipOf(const volume::VolumePartition& partition);

/// The first grid point of `march` (phaseOrigin + k step) at or after t, on the parameter of the
/// unit-direction ray the marcher works in (t itself when infinite).
double gridPointFrom(double t, const core::MarchSettings& march);

/// The stretch [g0, g1] of world-space `ray` that belongs to `brick`: its entry and exit (the
/// slabs in index space; the same plane gives the same t on both sides of it, to the bit)
/// rounded up to grid points of `march` on the rescaled unit ray, so that the pieces of
/// neighbouring bricks meet at one grid point. False when the ray misses the brick's lattice.
bool brickGridRange(const core::Ray& ray, const BrickClip& brick, const core::MarchSettings& march, double& g0,
                    double& g1);

}  // namespace mfrt::scenes
