// Blackbody emission for temperature grids, the convention of production VDBs (Houdini, USD,
// pbrt-v4): a temperature in kelvin gives the colour of pbrt-v4's normalised blackbody
// spectrum, Planck's law divided by its value at the peak wavelength (Wien's law), so the
// colour is bounded (Y <= 1) at every temperature and `emissionScale` sets the brightness.
// Computed once per table at load (CIE 1931 2-degree observer to linear sRGB); the render
// loop only interpolates the table.
#pragma once

#include <cmath>
#include <vector>

#include "core/math.h"

namespace mfrt::core {

/// Linear sRGB (Rec. 709 primaries, D65 white) of the normalised blackbody spectrum
/// B(lambda, T) / B(lambda_max(T), T) at `kelvin`: CIE 1931 2-degree XYZ (the 5 nm table,
/// interpolated linearly, integrated at 1 nm over 380-780 nm) divided by the integral of
/// y-bar, then XYZ -> linear sRGB. 0 for T <= 0 (and NaN). Channels may be slightly negative
/// for very low temperatures (outside the sRGB gamut) and exceed 1 (red near 4000 K).
DVec3 blackbodyRgb(double kelvin);

/// blackbodyRgb times a scale, tabulated over [0, maxKelvin] and interpolated linearly:
/// for the per-sample lookup. Temperatures beyond maxKelvin take its colour, <= 0 none.
/// Immutable after construction, so one table serves every thread.
class BlackbodyTable {
 public:
  /// `entries` >= 2 samples of scale * blackbodyRgb(T) at T = k maxKelvin / (entries - 1).
  BlackbodyTable(double maxKelvin, double scale, int entries = 4096);

  /// Emitted RGB at `kelvin` (linear between table entries).
  Vec3 operator()(double kelvin) const {
    if (!(kelvin > 0.0) || m_rgb.size() < 2) return Vec3(0.0f);
    const double x = std::min(kelvin * m_perKelvin, double(m_rgb.size() - 1));
    const std::size_t i = std::min(std::size_t(x), m_rgb.size() - 2);
    const float f = float(x - double(i));
    return m_rgb[i] + f * (m_rgb[i + 1] - m_rgb[i]);
  }

  double maxKelvin() const { return m_maxKelvin; }

 private:
  std::vector<Vec3> m_rgb;
  double m_maxKelvin = 0.0;
  double m_perKelvin = 0.0;  ///< entries per kelvin
};

}  // namespace mfrt::core
