// One scalar field of a volume, stored as an OpenVDB float grid. OpenVDB types stay in
// the .cpp files (they are slow to compile and must not leak into module headers); this
// header speaks mfrt types. Grids are immutable after load and shared read-only between
// threads; each thread samples through its own accessor (see volume_integrator.h).
#pragma once

#include <memory>
#include <string>

#include "core/math.h"

namespace mfrt::volume {

struct ProceduralDesc;

/// Scalar field on a sparse grid with an affine index-to-world transform.
class VolumeGrid {
 public:
  /// Reads grid `gridName` from a .vdb file. float, double and half grids are read as
  /// float. Throws IoError (missing/corrupt file), SceneError (no such grid; lists the
  /// grids present), UnsupportedError (other value types, non-affine transforms).
  static std::shared_ptr<const VolumeGrid> fromFile(const std::string& path,
                                                    const std::string& gridName);
  /// Builds a procedural field at load time (see procedural_volume.h).
  static std::shared_ptr<const VolumeGrid> fromProcedural(const ProceduralDesc& desc);

  ~VolumeGrid();

  const std::string& name() const { return m_name; }
  /// World-space box holding every point whose trilinear sample can differ from the
  /// background: the active voxels' index box widened by one voxel (interpolation support).
  const Box3& worldBounds() const { return m_worldBounds; }
  /// Mean world length of a voxel edge (cube root of the voxel volume).
  double voxelSize() const { return m_voxelSize; }
  /// Minimum and maximum over active voxels and tiles.
  double minValue() const { return m_minValue; }
  double maxValue() const { return m_maxValue; }
  std::uint64_t activeVoxelCount() const { return m_activeVoxels; }

  /// The OpenVDB grid behind this field (an openvdb::FloatGrid), for volume/ internals.
  struct Impl;
  const Impl& impl() const { return *m_impl; }

 private:
  explicit VolumeGrid(std::unique_ptr<Impl> impl, std::string name);
  std::unique_ptr<Impl> m_impl;
  std::string m_name;
  Box3 m_worldBounds;
  double m_voxelSize = 1.0;
  double m_minValue = 0.0, m_maxValue = 0.0;
  std::uint64_t m_activeVoxels = 0;
};

}  // namespace mfrt::volume
