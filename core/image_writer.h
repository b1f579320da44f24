// Writes a Film through OpenImageIO, choosing the format by extension: EXR keeps float
// premultiplied RGBA, a T channel and the AOVs; PNG and TGA are 8-bit sRGB with straight
// (un-premultiplied) alpha, or composited over the background on request; formats without
// alpha are composited over the background. Writes go to a temporary file renamed at the
// end, so a failed write never leaves a half-written image or clobbers an existing one.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/film.h"

namespace mfrt::core {

/// A 4 x 4 matrix as EXR's m44f holds it: 16 floats, element (row i, column j) at 4 i + j.
struct MetadataMatrix {
  std::array<float, 16> rowMajor{};
};
/// A typed metadata value: EXR stores int, float, string and m44f attributes as such; the
/// other formats get each as text.
using MetadataValue = std::variant<int, float, std::string, MetadataMatrix>;
/// Image metadata (render settings), written under the names given (no prefix added).
using ImageMetadata = std::vector<std::pair<std::string, MetadataValue>>;
/// `m` (glm, column vectors: p' = m p) as EXR's row-major m44f, the layout pbrt-v4 writes.
MetadataMatrix metadataMatrix(const DMat4& m);

/// How the 8-bit formats that have an alpha channel (.png, .tga) store the film.
enum class DisplayAlpha {
  /// sRGB of the straight colour C / A (0 where A = 0) and A, linear, in the alpha channel:
  /// what compositing programs expect of PNG (premultiplied 8-bit sRGB would lose the colour
  /// of faint pixels and is not what PNG means).
  Straight,
  /// sRGB of C + T background, no alpha channel (as JPEG, BMP and HDR always are).
  OverBackground,
};

/// Throws UnsupportedError for an unknown extension. Call before rendering to fail fast.
void checkOutputPath(const std::string& path);

/// Writes `film` to `path`, the format by its extension: .exr (float premultiplied RGBA, T and
/// the AOVs: samples, subdivisions, depth, normal.X/Y/Z), .tif/.tiff (float premultiplied RGBA), .hdr (float RGB over `background`,
/// linear: no alpha channel there), .png/.tga (8-bit sRGB, RGBA as `alpha` says),
/// .jpg/.jpeg/.bmp (8-bit sRGB RGB over `background`).
/// Throws IoError on failure; the file at `path` is then untouched.
void writeImage(const Film& film, const std::string& path, const Vec3& background,
                const ImageMetadata& metadata, DisplayAlpha alpha = DisplayAlpha::Straight);

/// Reads an image's float channels as the file stores them (straight alpha stays straight;
/// 8-bit values scaled to [0, 1], still sRGB-encoded), for tests and tools; with channel names.
struct ImageData {
  int width = 0, height = 0;
  std::vector<std::string> channels;
  std::vector<float> pixels;  ///< interleaved, row 0 at the top
  /// The file's int, float, string and 4 x 4 float matrix attributes, by the names OIIO
  /// gives them (it lower-cases some standard ones: worldtocamera); others are left out.
  ImageMetadata metadata;
};
ImageData readImage(const std::string& path);

}  // namespace mfrt::core
