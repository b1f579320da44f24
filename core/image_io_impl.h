// The boundary between mfrt_core and its image I/O module, libmfrt_image_io (core/image_writer.cpp
// and OpenImageIO behind it). OpenImageIO's dependency tree (OpenCV's video and codec modules,
// GStreamer, GDAL, FFmpeg, DCMTK: about 250 shared libraries, most bound at load) costs a
// process about 0.5 s of CPU to load, more than rendering the default scene's volume, so
// mfrt_core opens the module on first use (core/image_io.cpp) instead of linking it: `mfrt
// info`, `--help`, conversions and library users that never read or write an image never pay.
// Internal: not installed (*_impl.h).
#pragma once

#include <string>

#include "core/image_writer.h"

namespace mfrt::core::detail {

/// What the module hands mfrt_core: its implementations of image_writer.h's functions.
struct ImageIoTable {
  static constexpr int kVersion = 2;  ///< raised whenever a signature below changes
  int version = kVersion;
  // checkOutputPath is mfrt_core's own (core/image_format.cpp): no image library needed.
  void (*writeImage)(const Film& film, const std::string& path, const Vec3& background,
                     const ImageMetadata& metadata, DisplayAlpha alpha) = nullptr;
  ImageData (*readImage)(const std::string& path) = nullptr;
};

/// The module's file name, looked for beside libmfrt_core first, then on the library path.
constexpr const char* kImageIoModuleName = "libmfrt_image_io.so";
/// The module's one exported entry point.
constexpr const char* kImageIoEntryPoint = "mfrt_image_io_table";

}  // namespace mfrt::core::detail
