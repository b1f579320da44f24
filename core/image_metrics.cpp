// See image_metrics.h.
#include "core/image_metrics.h"

#include <cmath>
#include <limits>

#include "core/errors.h"

namespace mfrt::core {

ImageError compareFilms(const Film& film, const Film& reference) {
  if (film.width() != reference.width() || film.height() != reference.height())
    throw Error("compareFilms: sizes differ");
  ImageError e;
  double sumRgba = 0.0, sumT = 0.0;
  for (int y = 0; y < film.height(); ++y)
    for (int x = 0; x < film.width(); ++x) {
      const Vec4 d = film.rgba(x, y) - reference.rgba(x, y);
      for (int c = 0; c < 4; ++c) {
        sumRgba += double(d[c]) * d[c];
        e.maxRgba = std::max(e.maxRgba, std::abs(double(d[c])));
      }
      const double dt = double(film.transparency(x, y)) - reference.transparency(x, y);
      sumT += dt * dt;
      e.maxT = std::max(e.maxT, std::abs(dt));
    }
  const double n = double(film.width()) * film.height();
  e.rmseRgba = std::sqrt(sumRgba / (4.0 * n));
  e.rmseT = std::sqrt(sumT / n);
  e.psnr = e.rmseRgba > 0.0 ? -20.0 * std::log10(e.rmseRgba) : std::numeric_limits<double>::infinity();
  return e;
}

}  // namespace mfrt::core
