// Volumes from OpenVDB grids the embedding program already holds (no file): the one mfrt
// header that speaks OpenVDB types, kept apart so volume.h and everything above it stay
// free of OpenVDB. Include it only where you build volumes from grids, and link
// mfrt::openvdb (mfrt's volume module plus OpenVDB itself).
#pragma once

#include <openvdb/openvdb.h>

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "volume/field.h"
#include "volume/volume.h"

namespace mfrt::volume {

/// Adds `grid` as the field described by `desc` (its name, component, mask, interpolation,
/// label; `file`, `grid`, `gridIndex`, `procedural` and `from` must be empty). The grid goes
/// through the same checks as a file grid (value type, affine transform; a transform other
/// than the first field's puts the field on its own lattice, field_lattice.h). Float and int64 grids are shared, not copied: do not modify
/// them afterwards (volumes are immutable and read from several threads); other value types
/// are converted. Returns the field index. Throws SceneError / UnsupportedError.
std::size_t addGridField(VolumeBuilder& builder, openvdb::GridBase::ConstPtr grid, FieldDesc desc);

/// Convenience: a volume of one field per (name, grid), each with the defaults of FieldDesc
/// (trilinear, not a label). Throws like addGridField.
std::shared_ptr<const Volume> volumeFromGrids(
    const std::vector<std::pair<std::string, openvdb::GridBase::ConstPtr>>& grids);

}  // namespace mfrt::volume
