// A multi-field volume: named fields, each with its own affine index-to-world transform, the
// first field's being the reference lattice (paper section 2: a voxel is a container of fields;
// fields on other lattices: field_lattice.h), read from one or more .vdb files or built
// procedurally. The OpenVDB grids stay behind the pimpl (volume_impl.h); this header speaks
// mfrt types. A Volume is immutable after VolumeBuilder::build() and shared read-only
// between threads; each thread samples it through its own accessors (volume_integrator.h).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"
#include "volume/field.h"

namespace mfrt::volume {

/// Fields on sparse grids, each with its own affine index-to-world transform (the first
/// field's is the reference lattice).
class Volume {
 public:
  ~Volume();

  /// Number of fields (>= 1).
  std::size_t fieldCount() const { return m_fields.size(); }
  /// Field i's description, i < fieldCount().
  const FieldInfo& field(std::size_t i) const { return m_fields[i]; }
  /// Index of the field called `name`, if any.
  std::optional<std::size_t> findField(const std::string& name) const;
  /// World-space box holding every point where some field can differ from its background:
  /// the union of the fields' active index boxes, each widened by one voxel (interpolation
  /// support), mapped to world space.
  const Box3& worldBounds() const { return m_worldBounds; }
  /// Mean world length of a voxel edge of the reference lattice (cube root of the voxel
  /// volume), world units.
  double voxelSize() const { return m_voxelSize; }

  /// The OpenVDB grids behind the fields, for volume/ internals (volume_impl.h).
  struct Impl;
  const Impl& impl() const { return *m_impl; }

 private:
  friend class VolumeBuilder;
  friend struct VolumeBuilderAccess;  // derived volumes (volume_impl.h)
  Volume(std::unique_ptr<Impl> impl, std::vector<FieldInfo> fields);
  std::unique_ptr<Impl> m_impl;
  std::vector<FieldInfo> m_fields;
  Box3 m_worldBounds;
  double m_voxelSize = 1.0;
};

/// Builds a Volume field by field, so a loader can name the field that failed. Reads each
/// .vdb file once (all its grids, so duplicates keep their positions) and shares one
/// integer grid between the masked sub-fields cut from it. Not thread-safe.
class VolumeBuilder {
 public:
  VolumeBuilder();
  ~VolumeBuilder();
  VolumeBuilder(const VolumeBuilder&) = delete;
  VolumeBuilder& operator=(const VolumeBuilder&) = delete;

  /// Loads and validates one field; returns its index. Throws IoError (missing/corrupt
  /// file), SceneError (no such grid or index, ambiguous name, duplicate field name, mask on
  /// a non-integer grid, component on a scalar grid), UnsupportedError (value type,
  /// non-affine or singular transform). A transform differing from the first field's is
  /// kept: the field is sampled on its own lattice (field_lattice.h).
  std::size_t add(const FieldDesc& desc);
  /// The volume of the fields added so far. Throws SceneError when none was added.
  std::shared_ptr<const Volume> build();

  /// Grid names of a .vdb file in file order (duplicates repeated), for messages and tools.
  /// Throws IoError.
  static std::vector<std::string> gridNames(const std::string& path);

 private:
  friend struct VolumeBuilderAccess;  // in-memory grids (openvdb_interop.h)
  struct State;
  std::unique_ptr<State> m_state;
};

/// Convenience: a one-field volume (the single-field shorthand of the scene format).
std::shared_ptr<const Volume> makeSingleFieldVolume(const FieldDesc& desc);

}  // namespace mfrt::volume
