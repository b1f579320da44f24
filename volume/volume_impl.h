// Private to volume/*.cpp: the OpenVDB grids behind a Volume. Including this header pulls
// in OpenVDB; never include it from a header outside volume/. Every field is stored either
// as a float grid (float, double, vec3 component/magnitude) or as an int64 grid (int32,
// int64, bool, mask, procedural labels) read through an optional bit mask.
#pragma once

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridHandle.h>
#include <nanovdb/util/HostBuffer.h>
#include <openvdb/openvdb.h>

#include <optional>
#include <vector>

#include "volume/brick_grid.h"
#include "volume/masked_field.h"
#include "volume/procedural_volume.h"
#include "volume/volume.h"

namespace mfrt::volume {

/// One field's storage: exactly one of the grids is set.
struct FieldStorage {
  openvdb::FloatGrid::ConstPtr floatGrid;
  /// The same float grid in NanoVDB's read-only layout (built at VolumeBuilder::build), which
  /// the renderer samples by default: same values, cheaper traversal (no child pointers).
  std::shared_ptr<const nanovdb::GridHandle<nanovdb::HostBuffer>> nanoGrid;
  /// The same float grid as dense bricks (brick_grid.h), the single-field path's default
  /// reads; null when the bricks would exceed kMaxBrickBytes (NanoVDB is read instead).
  std::shared_ptr<const BrickGrid> bricks;
  openvdb::Int64Grid::ConstPtr intGrid;
  std::optional<MaskedField> mask;  ///< integer fields only; none = the voxel's value
  Box3 worldBounds;                 ///< active voxels widened by one voxel, world units
  /// The field's own index-to-world transform (affine); the same object as Volume::Impl's
  /// when it equals the reference (field_lattice.h).
  openvdb::math::Transform::ConstPtr transform;
  /// False when `transform` differs from the reference: the field is sampled at its own index
  /// point (field_lattice.h), on the general multi-field path only.
  bool onReferenceLattice = true;
};

struct Volume::Impl {
  /// The reference lattice: the first field's transform, affine. March steps, block ranges and
  /// extinction bounds are in its index space; fields on other lattices are mapped to it.
  openvdb::math::Transform::ConstPtr transform;
  std::vector<FieldStorage> fields;              ///< parallel to Volume::field(i)
  /// True when every field is on the reference lattice.
  bool oneLattice() const {
    for (const FieldStorage& f : fields)
      if (!f.onReferenceLattice) return false;
    return true;
  }
};

/// Memory the bricks of one field may take (bytes); larger fields are sampled through NanoVDB.
constexpr std::size_t kMaxBrickBytes = std::size_t{1} << 30;

/// Field value of integer voxel `v`: masked and shifted, or the signed value itself.
inline float integerFieldValue(std::int64_t v, const std::optional<MaskedField>& mask) {
  return mask ? mask->value(static_cast<std::uint64_t>(v)) : static_cast<float>(v);
}

/// Builds a procedural field: an openvdb::FloatGrid, or an Int64Grid when desc.integer().
/// Throws SceneError for invalid parameters.
openvdb::GridBase::Ptr buildProceduralGrid(const ProceduralDesc& desc);

/// Initialises OpenVDB once per process (thread-safe).
void initializeOpenVdb();

/// For openvdb_interop.cpp: lets a builder read caller-owned grids as if they were the
/// grids of a .vdb file named `key` (never opened), so they go through the same checks.
struct VolumeBuilderAccess {
  static void registerGrids(VolumeBuilder& builder, const std::string& key,
                            std::vector<openvdb::GridBase::Ptr> grids);

  /// What builder.build() and the scene load allocate beyond the grids already read, bytes:
  /// the NanoVDB copies of float grids, the bricks (brick_grid.h) and the block ranges of
  /// empty-space skipping. Upper bounds from the trees' node counts; build() checks their sum
  /// with core::requireMemory first (issue 19).
  struct MemoryEstimate {
    double nanoVdb = 0.0, bricks = 0.0, blockRanges = 0.0;
    double total() const { return nanoVdb + bricks + blockRanges; }
  };
  static MemoryEstimate estimateBuildMemory(const VolumeBuilder& builder);
  /// `volume` with field `index` replaced by the float grid `grid` (same transform, which is
  /// checked), described as `source`; the other fields' grids are shared, not copied.
  /// Throws SceneError when the transform differs.
  static std::shared_ptr<const Volume> withFloatField(const Volume& volume, std::size_t index,
                                                      openvdb::FloatGrid::Ptr grid,
                                                      const std::string& source);
  /// `volume` with a new float field `name` (trilinear, not a label) inserted before field
  /// `index` (index == fieldCount appends), described as `source`; the other fields' grids
  /// are shared. Throws SceneError when the transform differs or the name is taken.
  static std::shared_ptr<const Volume> withInsertedFloatField(const Volume& volume, std::size_t index,
                                                              const std::string& name,
                                                              openvdb::FloatGrid::Ptr grid,
                                                              const std::string& source);
};

}  // namespace mfrt::volume
