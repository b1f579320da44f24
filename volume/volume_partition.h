// Loading part of a volume (data-parallel rendering, issue 21, docs/distributed.md): a process
// that renders one brick reads only the brick's voxels and a ghost layer around it, while every
// figure a scene takes from the whole volume (value ranges for default table ranges, active
// voxel counts, world bounds) stays the whole volume's: VolumeBuilder computes them over the
// brick's own voxels and a caller-supplied reduction (an MPI all-reduce in tools/mpi_render.cpp)
// combines them over the processes. Process-wide, set before the scene is loaded; this header
// speaks mfrt types only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "core/math.h"

namespace mfrt::volume {

/// One field's figures over one brick's voxels (ghosts excluded), to be combined over bricks.
struct FieldTotals {
  std::uint64_t activeVoxels = 0;    ///< active voxels (tiles counted voxel by voxel)
  std::uint64_t nonFiniteValues = 0; ///< NaN/Inf values (active or not) before sanitising
  double minValue = 0.0, maxValue = 0.0;  ///< over active values; meaningful when activeVoxels > 0
  IVec3 activeLower{0}, activeUpper{-1};  ///< inclusive index box of the active voxels (empty: upper < lower)
};

/// The part of a volume this process loads.
struct VolumePartition {
  IVec3 lower{0}, upper{0};  ///< the brick's voxels [lower, upper), index space (+-2^30: unbounded)
  int ghost = 3;             ///< voxels read beyond each face (docs/distributed.md: 2 + ceil(step))
  /// Combines this process's totals with the other processes' (in place, every field in order);
  /// called collectively once per field by VolumeBuilder::add. Null: no other process.
  std::function<void(FieldTotals&)> reduce;
  /// The volume's index-to-world transform (the plan's; column vectors): the brick's world planes.
  DMat4 indexToWorld{1.0};
  /// In-place sums over the processes, every process passing the same count (collective; an MPI
  /// all-reduce in tools/mpi_render.cpp): the shadow grid's optical depths (doubles) and the
  /// decoder shadow field's slices (floats; a process contributes 0 where it does not own a
  /// voxel, so the sum is the owner's value to the bit). Null: no other process.
  std::function<void(double*, std::size_t)> sumDoubles;
  std::function<void(float*, std::size_t)> sumFloats;
  /// In-place union over the processes of an inclusive index box (empty: upper < lower).
  std::function<void(IVec3& lower, IVec3& upper)> unionBox;

  /// The voxels read: the brick widened by the ghost layer, inclusive.
  IVec3 readLower() const;
  IVec3 readUpper() const;  ///< inclusive
  /// True when index voxel `v` belongs to the brick (not a ghost).
  bool owns(const IVec3& v) const {
    return v.x >= lower.x && v.y >= lower.y && v.z >= lower.z && v.x < upper.x && v.y < upper.y && v.z < upper.z;
  }
};

/// Sets the partition the VolumeBuilders of this process apply (null: whole volumes, the
/// default). Not thread-safe: set it before loading, from the main thread.
void setVolumePartition(std::shared_ptr<const VolumePartition> partition);
/// The partition in force, or null.
std::shared_ptr<const VolumePartition> volumePartition();

}  // namespace mfrt::volume
