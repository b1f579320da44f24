// See image_format.h. checkOutputPath (image_writer.h) lives here too: it needs no image
// library, only the extension and the output target (core/output_file.h).
#include "core/image_format.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/errors.h"
#include "core/image_writer.h"
#include "core/output_file.h"

namespace mfrt::core {

namespace {
constexpr const char* kExtensions = ".exr, .tif, .tiff, .hdr, .png, .jpg, .jpeg, .bmp or .tga";
}  // namespace

ImageFormat imageFormatOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".exr") return ImageFormat::Exr;
  if (ext == ".tif" || ext == ".tiff") return ImageFormat::FloatRgba;
  if (ext == ".hdr") return ImageFormat::FloatRgb;
  if (ext == ".png" || ext == ".tga") return ImageFormat::DisplayWithAlpha;
  if (ext == ".jpg" || ext == ".jpeg" || ext == ".bmp") return ImageFormat::Display;
  throw UnsupportedError(path + ": unsupported output format '" + ext + "' (expected " + kExtensions + ")");
}

void checkOutputPath(const std::string& path) {
  imageFormatOf(path);
  resolveOutputTarget(path);  // folder, special files, symlinks (core/output_file.h)
}

}  // namespace mfrt::core
