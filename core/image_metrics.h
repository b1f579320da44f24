// Error of a rendered film against a reference film, in the quantities studies report:
// premultiplied RGBA (what a compositor consumes) and the transparency T.
#pragma once

#include "core/film.h"

namespace mfrt::core {

/// Differences of one film against a reference of the same size.
struct ImageError {
  double rmseRgba = 0.0;  ///< root mean square over all pixels and the 4 RGBA channels
  double maxRgba = 0.0;   ///< largest absolute channel difference
  double rmseT = 0.0;     ///< root mean square of T
  double maxT = 0.0;
  double psnr = 0.0;      ///< 20 log10(1 / rmseRgba), dB; +inf when identical
};

/// Throws mfrt::Error when the sizes differ.
ImageError compareFilms(const Film& film, const Film& reference);

}  // namespace mfrt::core
