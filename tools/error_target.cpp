// See error_target.h.
#include "tools/error_target.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

#include "core/errors.h"
#include "core/parallel.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

namespace {

/// A whole string as a finite double, or NaN.
double numberOrNaN(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return end && *end == '\0' ? v : std::nan("");
}

}  // namespace

double parseMaxError(const std::string& text, const std::string& option) {
  double value = std::nan("");
  const auto slash = text.find('/');
  if (slash == std::string::npos) {
    value = numberOrNaN(text);
  } else {
    const double num = numberOrNaN(text.substr(0, slash)), den = numberOrNaN(text.substr(slash + 1));
    if (std::isfinite(num) && std::isfinite(den) && den != 0.0) value = num / den;
  }
  if (!std::isfinite(value) || !(value > 0.0))
    throw SceneError(option + " '" + text +
                     "': expected a finite error > 0 in premultiplied RGBA, as a number (0.004) or a fraction (1/255)");
  if (value >= 1.0)
    throw SceneError(option + " '" + text + "': an error of 1 or more bounds nothing (RGBA lies in [0, 1])");
  if (value < kMinMaxError) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", kMinMaxError);
    throw SceneError(option + " '" + text + "': below " + limit +
                     ", finer than the continuum reference it is measured against resolves in reasonable time");
  }
  return value;
}

ErrorNorm parseErrorNorm(const std::string& text) {
  if (text == "rmse") return ErrorNorm::Rmse;
  if (text == "max") return ErrorNorm::Max;
  throw SceneError("--error-norm '" + text + "': expected rmse (over all pixels) or max (largest pixel error)");
}

double referenceToleranceFor(double maxError) { return std::min(1e-5, maxError / 20.0); }

double checkToleranceFor(double maxError) { return std::max(referenceToleranceFor(maxError), maxError / 100.0); }

IVec2 pilotResolution(IVec2 frame, int rays) {
  const double pixels = double(frame.x) * double(frame.y);
  if (pixels <= double(rays)) return frame;
  const double scale = std::sqrt(double(rays) / pixels);
  const auto side = [&](int n) { return std::min(n, std::max(16, int(std::lround(n * scale)))); };
  return IVec2(side(frame.x), side(frame.y));
}

ErrorChoice chooseSettings(const ParetoOutcome& pilot, double maxError, ErrorNorm norm) {
  const double margin = norm == ErrorNorm::Rmse ? kRmseMargin : kMaxMargin;
  const double accept = maxError / margin;
  const char* normName = norm == ErrorNorm::Rmse ? "RMSE" : "max";
  ErrorChoice choice;
  choice.searched = pilot.rows.size();
  choice.pilotResolution = pilot.resolution;
  choice.cached = pilot.cached;
  const StudyRow* best = nullptr;     // cheapest within E / margin
  const StudyRow* closest = nullptr;  // lowest error overall
  for (const StudyRow& r : pilot.rows) {
    const double e = rowError(r, norm);
    if (!closest || e < rowError(*closest, norm)) closest = &r;
    if (!(e <= accept)) continue;
    ++choice.meeting;
    if (!best || r.medianSeconds < best->medianSeconds) best = &r;
  }
  if (!best) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "--max-error %.4g (%s): no setting of the search reaches it; the most accurate, %s, gives %.3g "
                  "on the %dx%d pilot (accepted: %.3g, E / %.2f); ask for at least %.2g",
                  maxError, normName, closest ? closest->value.c_str() : "-", closest ? rowError(*closest, norm) : 0.0,
                  pilot.resolution.x, pilot.resolution.y, accept, margin,
                  closest ? rowError(*closest, norm) * margin : 0.0);
    throw SceneError(text);
  }
  choice.pilot = *best;
  choice.settings = settingsOfRow(*best);
  choice.estimatedError = rowError(*best, norm);
  // How much the next-faster setting on the front misses E by: why nothing cheaper was taken.
  const StudyRow* faster = nullptr;
  for (std::size_t i : pilot.front) {
    const StudyRow& r = pilot.rows[i];
    if (r.medianSeconds < best->medianSeconds) faster = &r;
  }
  char text[640];
  std::snprintf(text, sizeof text,
                "chose %s: %s %.3g on the %dx%d pilot (accepted up to %.3g = E / %.2f), the fastest of %zu of %zu "
                "settings that meet it (%.3g s, %.2f samples/ray there)",
                best->value.c_str(), normName, choice.estimatedError, pilot.resolution.x, pilot.resolution.y, accept,
                margin, choice.meeting, choice.searched, best->medianSeconds, best->samplesPerRay);
  choice.why = text;
  if (faster) {
    std::snprintf(text, sizeof text, "; the next faster on the front, %s, gives %.3g", faster->value.c_str(),
                  rowError(*faster, norm));
    choice.why += text;
  }
  return choice;
}

ErrorCheck checkAgainstReference(const SceneRenderer& renderer, const core::Film& film, std::size_t pixels,
                                 double tolerance, int threads, unsigned seed) {
  const int width = film.width(), height = film.height();
  const std::size_t total = std::size_t(width) * std::size_t(height);
  pixels = std::min(pixels, total);
  // Distinct pixels, drawn without replacement (a partial Fisher-Yates shuffle).
  std::vector<std::size_t> order(total);
  for (std::size_t i = 0; i < total; ++i) order[i] = i;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < pixels; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, total - 1);
    std::swap(order[i], order[pick(rng)]);
  }
  std::vector<double> squared(pixels, 0.0), largest(pixels, 0.0);
  const auto start = std::chrono::steady_clock::now();
  core::parallelForTiles(int(pixels), 1, 16, threads, [&](const TileRect& t) {
    RenderOptions options;
    options.threads = 1;
    options.referenceTolerance = tolerance;
    for (int i = t.x0; i < t.x1; ++i) {
      const int x = int(order[std::size_t(i)] % std::size_t(width)), y = int(order[std::size_t(i)] / std::size_t(width));
      float rgbat[5];
      renderer.renderTile(TileRect{x, y, x + 1, y + 1}, rgbat, 0, options);
      const Vec4& mine = film.rgba(x, y);
      double sum = 0.0, big = 0.0;
      for (int c = 0; c < 4; ++c) {
        const double d = double(mine[c]) - double(rgbat[c]);
        sum += d * d;
        big = std::max(big, std::abs(d));
      }
      squared[std::size_t(i)] = sum;
      largest[std::size_t(i)] = big;
    }
  });
  ErrorCheck check;
  check.pixels = pixels;
  double sum = 0.0;
  for (std::size_t i = 0; i < pixels; ++i) {
    sum += squared[i];
    check.maxRgba = std::max(check.maxRgba, largest[i]);
  }
  check.rmseRgba = pixels > 0 ? std::sqrt(sum / (4.0 * double(pixels))) : 0.0;
  check.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return check;
}

std::string defaultPilotDir(const std::string& key) {
  namespace fs = std::filesystem;
  fs::path root;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) root = xdg;
  else if (const char* home = std::getenv("HOME"); home && *home) root = fs::path(home) / ".cache";
  else root = fs::temp_directory_path();
  std::ostringstream hash;
  hash << std::hex << std::hash<std::string>{}(key);
  return (root / "mfrt" / "pilots" / hash.str()).string();
}

}  // namespace mfrt::tools
