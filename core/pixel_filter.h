// Image-plane reconstruction filters for explicit supersampling (paper section 6, discrete
// side). Each pixel gathers its own N x N rays, placed at the centres of N x N equal strata of
// the filter's support square around the pixel centre, so positions are deterministic,
// symmetric, and N = 1 is exactly the single centre ray. The support may extend past the pixel
// border (tent: 1 px, Gaussian: 3 sigma), so neighbouring pixels' rays overlap.
#pragma once

#include <vector>

#include "core/math.h"

namespace mfrt::core {

enum class FilterKind { Box, Tent, Gaussian };

/// A pixel filter; validated by whoever builds it (scene loader), not per pixel.
struct PixelFilterDesc {
  FilterKind kind = FilterKind::Box;
  int samples = 1;      ///< N: N x N rays per pixel (>= 1)
  double sigma = 0.5;   ///< Gaussian standard deviation, pixels (> 0)
  double radius = 0.0;  ///< support half-width, pixels; 0 = default (box 0.5, tent 1, 3 sigma)
};

/// One sub-pixel ray: offset from the pixel centre (pixels) and its normalised weight.
struct FilterSample {
  double dx = 0.0;
  double dy = 0.0;
  double weight = 1.0;
};

/// Support half-width of `desc` in pixels (its default resolved).
double filterRadius(const PixelFilterDesc& desc);

/// Unnormalised kernel value at offset (dx, dy) pixels from the pixel centre; 0 outside.
double filterKernel(const PixelFilterDesc& desc, double dx, double dy);

/// The N x N stratified offsets of `desc` with weights summing to 1 (samples of zero weight,
/// e.g. the tent's corners, are dropped). Same result for every pixel: compute once per frame.
std::vector<FilterSample> filterSamples(const PixelFilterDesc& desc);

}  // namespace mfrt::core
