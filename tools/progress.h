// The render progress line of the `mfrt` command line: percent done, elapsed time and an
// estimate of the time left (linear in the fraction of tiles done). Pure functions of the
// fraction and the elapsed seconds, so they are tested without a clock.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace mfrt::tools {

/// "0.4 s", "12 s", "3 min 05 s", "2 h 07 min".
inline std::string formatDuration(double seconds) {
  char text[32];
  if (!(seconds >= 0.0) || !std::isfinite(seconds)) return "?";
  if (seconds < 10.0) {
    std::snprintf(text, sizeof text, "%.1f s", seconds);
  } else if (seconds < 60.0) {
    std::snprintf(text, sizeof text, "%.0f s", seconds);
  } else if (seconds < 3600.0) {
    const long s = std::lround(seconds);
    std::snprintf(text, sizeof text, "%ld min %02ld s", s / 60, s % 60);
  } else {
    const long m = std::lround(seconds / 60.0);
    std::snprintf(text, sizeof text, "%ld h %02ld min", m / 60, m % 60);
  }
  return text;
}

/// Fraction done after which the time left is estimated: before it, the first tiles (often
/// the empty border of the frame) say little about the rest.
constexpr double kProgressEstimateAfter = 0.02;

/// "rendering  40%, 2.0 s elapsed, about 3.0 s left" (no estimate before 2% or at 100%).
inline std::string progressLine(double fraction, double elapsedSeconds) {
  const double f = std::min(1.0, std::max(0.0, std::isfinite(fraction) ? fraction : 0.0));
  char text[128];
  const int percent = int(f * 100.0);
  if (f >= kProgressEstimateAfter && f < 1.0)
    std::snprintf(text, sizeof text, "rendering %3d%%, %s elapsed, about %s left", percent,
                  formatDuration(elapsedSeconds).c_str(),
                  formatDuration(elapsedSeconds * (1.0 - f) / f).c_str());
  else
    std::snprintf(text, sizeof text, "rendering %3d%%, %s elapsed", percent, formatDuration(elapsedSeconds).c_str());
  return text;
}

}  // namespace mfrt::tools
