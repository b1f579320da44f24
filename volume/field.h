// One named field of a multi-field volume (paper section 2: a voxel is a container of
// fields). A field is described by where its values come from (a grid of a .vdb file, by
// name or by index, or a procedural builder), how a stored voxel becomes one float (vec3
// component or magnitude, integer bit mask and shift), and how it is reconstructed between
// voxels. Plain descriptions only: the OpenVDB storage lives in volume_impl.h.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/math.h"
#include "volume/masked_field.h"
#include "volume/procedural_volume.h"

namespace mfrt::volume {

/// Reconstruction of a field between voxel centres (index space).
enum class Interpolation {
  Nearest,    ///< value of the nearest voxel centre (ties: the lower one)
  Trilinear,  ///< trilinear over the 8 surrounding voxel centres
};

/// How a vec3 grid becomes a scalar field; `Value` for scalar grids.
enum class FieldComponent { Value, X, Y, Z, Magnitude };

/// Where a field's values come from and how a voxel is read; validated by VolumeBuilder.
struct FieldDesc {
  std::string name;  ///< unique within the volume; decoder slots refer to it
  /// File source: `file` + `grid` (by name) or `file` + `gridIndex` (position in the file,
  /// 0-based, needed when two grids share a name). Empty `file` = procedural.
  std::string file;
  std::string grid;
  std::optional<int> gridIndex;
  std::optional<ProceduralDesc> procedural;  ///< procedural source instead of a file
  /// Third source: the grid of an earlier field of the same volume, shared, not copied
  /// (e.g. several masked sub-fields of one procedural packed grid). Its mask is not inherited.
  std::string from;
  FieldComponent component = FieldComponent::Value;  ///< only for vec3 grids
  std::optional<MaskedField> mask;  ///< only for integer grids: F = (v & mask) >> shift
  /// Reconstruction; empty = Nearest for label fields, Trilinear otherwise.
  std::optional<Interpolation> interpolation;
  bool label = false;  ///< category indices: never averaged in the mixed order
};

/// What a loaded field is, for messages, metadata and default table ranges.
struct FieldInfo {
  std::string name;
  std::string source;     ///< "file.vdb:grid[#index]" or "procedural:<kind>"
  std::string valueType;  ///< OpenVDB value type of the source grid ("float", "int32", ...)
  Interpolation interpolation = Interpolation::Trilinear;
  bool label = false;
  bool integer = false;   ///< stored as integer voxels (int32/int64/bool grids)
  double minValue = 0.0;  ///< minimum field value over active voxels and tiles
  double maxValue = 0.0;  ///< maximum field value over active voxels and tiles
  double background = 0.0;  ///< field value of inactive voxels
  std::uint64_t activeVoxels = 0;
  /// NaN/Inf values found in the source grid (active or inactive, voxels or tiles), each
  /// replaced by the background (and made inactive) at load: the documented policy, so one
  /// bad voxel cannot poison a ray (NaN) or turn opaque (Inf). Reported by `mfrt render`.
  std::uint64_t nonFiniteValues = 0;
};

}  // namespace mfrt::volume
