// An output image's format, from its file name alone: what core/image_writer.cpp stores for
// each extension. Kept out of the image I/O module (core/image_io_impl.h) so that checking an
// output path before a render does not wait for OpenImageIO's 0.5 s load; the module is then
// only needed to write, and loads while the frame renders.
#pragma once

#include <string>

namespace mfrt::core {

/// How a film is stored, by the file's extension:
///  Exr          float R G B A (premultiplied) T and the AOVs, linear;
///  FloatRgba    float R G B A, premultiplied (associated alpha), linear: TIFF;
///  FloatRgb     float R G B of the film over the background, linear: Radiance HDR, which has
///               no alpha channel (Debian's OpenImageIO 2.4 writes no PFM);
///  Display      8-bit R G B of the film over the background, sRGB-encoded: JPEG, BMP;
///  DisplayWithAlpha 8-bit sRGB with a straight alpha channel (DisplayAlpha::OverBackground
///               makes it Display): PNG, TGA.
enum class ImageFormat { Exr, FloatRgba, FloatRgb, Display, DisplayWithAlpha };

/// The format of `path` by its extension (case-insensitive). Throws UnsupportedError naming
/// the path, its extension and the ones supported.
ImageFormat imageFormatOf(const std::string& path);

}  // namespace mfrt::core
