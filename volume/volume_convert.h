// `mfrt convert`: scanner volumes (NIfTI through Debian's nifti library; NRRD, MetaImage,
// MGH/MGZ and VTI through volume/image_formats.h; or headerless raw files described by
// options) into one multi-grid .vdb. All inputs of one output must share
// dimensions and index-to-world transform, so their grids form one multi-field volume.
// Voxels equal to the background are left inactive, so the output is sparse. OpenVDB and
// NIfTI types stay in volume_convert.cpp; this header speaks mfrt types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

/// Voxel type of a raw file (also the names accepted by `--type`).
enum class RawVoxelType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

/// Parses "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32" (or "float"),
/// "float64" (or "double"). Throws SceneError naming the accepted names.
RawVoxelType parseRawVoxelType(const std::string& name);
/// The canonical name of a raw voxel type ("int16", ...).
const char* rawVoxelTypeName(RawVoxelType type);
/// Size of one voxel of `type` in bytes.
int rawVoxelBytes(RawVoxelType type);

/// Layout of a headerless raw file: x varies fastest, then y, then z.
struct RawLayout {
  IVec3 dims{0};                     ///< voxels along x, y, z (each > 0)
  RawVoxelType type = RawVoxelType::UInt8;
  bool bigEndian = false;            ///< byte order of multi-byte voxels in the file
  DVec3 spacing{1.0};                ///< world length of a voxel edge along x, y, z (> 0)
  DVec3 origin{0.0};                 ///< world position of voxel (0, 0, 0)'s centre
  std::uint64_t headerBytes = 0;     ///< bytes skipped at the start of the file
  std::string units;                 ///< spatial units written as metadata ("mm"), may be empty
};

/// One input of a conversion: the grid name in the output and the file it comes from.
struct ConvertInput {
  std::string gridName;
  std::string path;
};

/// Options shared by all inputs of one conversion.
struct ConvertOptions {
  double background = 0.0;     ///< voxels equal to this stay inactive; the grids' background
  bool forceFloat = false;     ///< write integer inputs as FloatGrid instead of Int32Grid
  std::string gridClass = "unknown";  ///< OpenVDB grid class: unknown, fog, level_set, staggered
  bool hasRawLayout = false;   ///< inputs that are not NIfTI are read with `raw`
  RawLayout raw;
};

/// What one converted grid turned out to be, for the command's report.
struct ConvertedGrid {
  std::string name;
  std::string sourcePath;
  std::string sourceFormat;    ///< "nifti-1", "nifti-2" or "raw int16le" etc.
  std::string valueType;       ///< OpenVDB value type name: "int32" or "float"
  std::string transformSource; ///< "sform", "qform", "pixdim" (NIfTI) or "options" (raw)
  IVec3 dims{0};
  DVec3 spacing{0.0};          ///< world length of the voxel edges along i, j, k
  std::uint64_t activeVoxels = 0;
  double minValue = 0.0, maxValue = 0.0;  ///< over the finite voxels of the input, background included
  /// NaN/Inf values in the input (after NIfTI scl_slope/scl_inter scaling, which can overflow):
  /// written as the background (inactive), as the renderer would treat them; raw and NIfTI alike.
  /// The sum of the three counts below.
  std::uint64_t nonFiniteVoxels = 0;
  std::uint64_t nanVoxels = 0;          ///< stored (or scaled to) NaN
  std::uint64_t infVoxels = 0;          ///< stored (or scaled to) +-Inf
  std::uint64_t beyondFloatVoxels = 0;  ///< finite, but beyond the float range (scl_slope 1e38)
  /// Header repairs the command should print ("pixdim[1] = -2: ..."), one per line.
  std::vector<std::string> warnings;
};

/// True for paths that name NIfTI files (.nii, .nii.gz, .hdr, .hdr.gz).
bool isNiftiPath(const std::string& path);
/// True for paths of a format with its own header: NIfTI, or NRRD (.nrrd, .nhdr), MetaImage
/// (.mha, .mhd), FreeSurfer MGH (.mgh, .mgz) and VTK image data (.vti), volume/image_formats.h.
/// Anything else is read as raw.
bool hasImageHeader(const std::string& path);

/// Reads every input and writes their grids, in order, to one .vdb at `outputPath`: first to
/// a temporary file in the same folder, renamed over `outputPath` only when complete, so a
/// failed conversion leaves any existing output untouched.
/// Throws IoError (missing, unreadable or short input; unwritable output), SceneError (bad
/// options, duplicate grid names, inputs whose dimensions or transforms differ),
/// UnsupportedError (NIfTI data types other than real scalars, 4-D data with more than one
/// volume, uint32 values beyond int32 without forceFloat).
std::vector<ConvertedGrid> convertToVdb(const std::vector<ConvertInput>& inputs,
                                        const std::string& outputPath,
                                        const ConvertOptions& options);

}  // namespace mfrt::volume
