// OpenImageIO stays inside this file (ARCHITECTURE.md: OIIO only in the film writer).
#include "core/image_writer.h"

#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "core/errors.h"
#include "core/image_format.h"
#include "core/output_file.h"

namespace mfrt::core {
namespace fs = std::filesystem;
namespace {

using Format = ImageFormat;

/// The sRGB transfer curve (IEC 61966-2-1) of a linear value clamped to [0, 1].
float srgbEncode(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

/// A float as text that reads back to the same float (9 significant digits).
std::string shortest(float v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", double(v));
  return text;
}

/// `value` as `name` in `spec`: typed for EXR (int, float, string, m44f attributes), as text
/// for the other formats (their writers keep strings: PNG text chunks, TIFF tags).
void setAttribute(OIIO::ImageSpec& spec, const std::string& name, const MetadataValue& value, bool typed) {
  if (const auto* s = std::get_if<std::string>(&value)) {
    spec.attribute(name, *s);
  } else if (!typed) {
    std::string text;
    if (const auto* i = std::get_if<int>(&value)) text = std::to_string(*i);
    else if (const auto* f = std::get_if<float>(&value)) text = shortest(*f);
    else
      for (float v : std::get<MetadataMatrix>(value).rowMajor) text += (text.empty() ? "" : " ") + shortest(v);
    spec.attribute(name, text);
  } else if (const auto* i = std::get_if<int>(&value)) {
    spec.attribute(name, *i);
  } else if (const auto* f = std::get_if<float>(&value)) {
    spec.attribute(name, *f);
  } else {
    spec.attribute(name, OIIO::TypeMatrix44, std::get<MetadataMatrix>(value).rowMajor.data());
  }
}

}  // namespace

void writeImage(const Film& film, const std::string& path, const Vec3& background,
                const ImageMetadata& metadata, DisplayAlpha alpha) {
  checkOutputPath(path);
  Format format = imageFormatOf(path);
  if (format == Format::DisplayWithAlpha && alpha == DisplayAlpha::OverBackground) format = Format::Display;
  const int w = film.width(), h = film.height();
  std::vector<std::string> names;
  std::vector<float> pixels;
  if (format == Format::Exr) {
    names = {"R", "G", "B", "A", "T"};
    if (film.aovs().samples) names.push_back("samples");
    if (film.aovs().subdivisions) names.push_back("subdivisions");
    if (film.aovs().depth) names.push_back("depth");
    if (film.aovs().normal) names.insert(names.end(), {"normal.X", "normal.Y", "normal.Z"});
    if (film.aovs().error) names.push_back("error");
    pixels.reserve(std::size_t(w) * h * names.size());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Vec4& c = film.rgba(x, y);
        pixels.insert(pixels.end(), {c.r, c.g, c.b, c.a, film.transparency(x, y)});
        if (film.aovs().samples) pixels.push_back(film.samples(x, y));
        if (film.aovs().subdivisions) pixels.push_back(film.subdivisions(x, y));
        if (film.aovs().depth) pixels.push_back(film.depth(x, y));
        if (film.aovs().normal) {
          const Vec3 n = film.normal(x, y);
          pixels.insert(pixels.end(), {n.x, n.y, n.z});
        }
        if (film.aovs().error) pixels.push_back(film.error(x, y));
      }
  } else if (format == Format::FloatRgba) {
    names = {"R", "G", "B", "A"};
    pixels.reserve(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Vec4& c = film.rgba(x, y);
        pixels.insert(pixels.end(), {c.r, c.g, c.b, c.a});
      }
  } else if (format == Format::DisplayWithAlpha) {
    // Straight alpha: the colour is C / A (the film's premultiplied C over its opacity A),
    // sRGB-encoded; A stays linear (coverage, not light). A = 0 keeps no colour.
    names = {"R", "G", "B", "A"};
    pixels.reserve(std::size_t(w) * h * 4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Vec4& c = film.rgba(x, y);
        const float a = std::clamp(c.a, 0.0f, 1.0f);
        for (int k = 0; k < 3; ++k) pixels.push_back(a > 0.0f ? srgbEncode(c[k] / a) : 0.0f);
        pixels.push_back(a);
      }
  } else {
    // No alpha channel: premultiplied C over the background, C + T * background.
    names = {"R", "G", "B"};
    pixels.reserve(std::size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Vec4& c = film.rgba(x, y);
        const float t = film.transparency(x, y);
        for (int k = 0; k < 3; ++k) {
          const float v = c[k] + t * background[k];
          // Display-referred 8 bits: encode with the sRGB transfer curve.
          pixels.push_back(format == Format::Display ? srgbEncode(v) : v);
        }
      }
  }
  const int nc = int(names.size());
  const bool display = format == Format::Display || format == Format::DisplayWithAlpha;
  OIIO::ImageSpec spec(w, h, nc, display ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.alpha_channel = nc == 4 || format == Format::Exr ? 3 : -1;
  if (format == Format::Exr) spec.attribute("compression", "zip");
  if (format == Format::FloatRgba) spec.attribute("oiio:UnassociatedAlpha", 0);  // premultiplied
  // Already straight: OIIO's PNG and TGA writers would otherwise un-premultiply once more.
  if (format == Format::DisplayWithAlpha) spec.attribute("oiio:UnassociatedAlpha", 1);
  if (format != Format::Exr) spec.attribute("oiio:ColorSpace", display ? "sRGB" : "linear");
  spec.attribute("Software", "mfrt");  // a caller's "Software" below replaces it
  for (const auto& [key, value] : metadata) setAttribute(spec, key, value, format == Format::Exr);

  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw IoError(path + ": cannot create image writer: " + OIIO::geterror());
  // A temporary file in the target's folder, renamed at the end (atomic), or the target
  // itself for a character device or FIFO (core/output_file.h).
  const OutputTarget target = resolveOutputTarget(path);
  TemporaryOutput tmp(target);
  if (!out->open(tmp.path(), spec))
    throw IoError(path + ": cannot open for writing: " + out->geterror());
  const bool ok = out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
  const std::string writeError = ok ? std::string() : out->geterror();
  const bool closed = out->close();
  if (!ok || !closed) throw IoError(path + ": write failed: " + (ok ? out->geterror() : writeError));
  tmp.commit();
}

ImageData readImage(const std::string& path) {
  // Straight alpha as stored: OIIO's PNG and TGA readers premultiply unless asked not to.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw IoError(path + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  ImageData data;
  data.width = spec.width;
  data.height = spec.height;
  data.channels = spec.channelnames;
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    const OIIO::TypeDesc t = p.type();
    const std::string name = p.name().string();
    if (t == OIIO::TypeInt) data.metadata.emplace_back(name, p.get_int());
    else if (t == OIIO::TypeFloat) data.metadata.emplace_back(name, p.get_float());
    else if (t == OIIO::TypeString) data.metadata.emplace_back(name, p.get_string());
    else if (t == OIIO::TypeMatrix44) {
      MetadataMatrix m;
      const float* v = static_cast<const float*>(p.data());
      std::copy(v, v + 16, m.rowMajor.begin());
      data.metadata.emplace_back(name, m);
    }
  }
  data.pixels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, data.pixels.data()))
    throw IoError(path + ": cannot read pixels: " + in->geterror());
  in->close();
  return data;
}

}  // namespace mfrt::core
