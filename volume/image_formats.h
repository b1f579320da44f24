// Readers for the medical and scientific image formats `mfrt convert` takes beside NIfTI and
// raw: NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), FreeSurfer MGH (.mgh, .mgz) and VTK image
// data (.vti, XML). Small readers of our own (with zlib for the compressed variants) rather
// than ITK or VTK, whose Debian development packages are tens of megabytes and slow a 2-core
// build. Each gives the voxel bytes as the file stores them and the index-to-world matrix;
// no OpenVDB here (volume_convert.cpp builds the grids).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/math.h"

namespace mfrt::volume {

/// Voxel type of an image read by one of these readers.
enum class ImageSample { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

/// One 3-D scalar image: voxel bytes in file order (x fastest, then y, then z).
struct ImageVolume {
  IVec3 dims{0};
  ImageSample sample = ImageSample::U8;
  bool bigEndian = false;       ///< byte order of `bytes` (ASCII data is decoded to host order)
  bool integer = true;          ///< the declared type is an integer type
  std::shared_ptr<std::vector<unsigned char>> bytes;  ///< dims.x * dims.y * dims.z voxels
  /// ijk -> xyz, row r = world coordinate r: world = M * (i, j, k, 1); voxel centres at integers.
  double indexToWorld[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  std::string format;           ///< "nrrd raw", "metaimage zlib", "mgh", "vti appended raw", ...
  std::string transformSource;  ///< which header keys gave the matrix ("space directions", ...)
  std::string units;            ///< spatial units when the file says ("mm"), else empty
};

/// The image formats of this module.
enum class ImageFormat { None, Nrrd, MetaImage, Mgh, Vti };

/// The format a path names by its extension (any case): .nrrd/.nhdr, .mha/.mhd, .mgh/.mgz
/// (also .mgh.gz), .vti; None for anything else.
ImageFormat imageFormatOfPath(const std::string& path);

/// Reads the image at `path` (format by extension). A .vti with several point-data arrays
/// gives the one named `preferredArray`, else its active Scalars, else its only array.
/// Throws IoError naming the file and the header key or byte position (missing, truncated,
/// malformed header, size mismatch), UnsupportedError for variants these readers do not take
/// (the message names them).
ImageVolume readImageFile(const std::string& path, const std::string& preferredArray = std::string());

}  // namespace mfrt::volume
