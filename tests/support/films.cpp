// See films.h.
#include "tests/support/films.h"

#include <gtest/gtest.h>

#include <cstring>

namespace mfrt::testing {

bool identicalFilms(const core::Film& a, const core::Film& b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::memcmp(a.rgbaBuffer().data(), b.rgbaBuffer().data(), a.rgbaBuffer().size() * sizeof(Vec4)) == 0 &&
         std::memcmp(a.transparencyBuffer().data(), b.transparencyBuffer().data(),
                     a.transparencyBuffer().size() * sizeof(float)) == 0;
}

void expectSameFilm(const core::Film& a, const core::Film& b) {
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      ASSERT_EQ(a.rgba(x, y), b.rgba(x, y)) << x << ", " << y;
      ASSERT_EQ(a.transparency(x, y), b.transparency(x, y)) << x << ", " << y;
    }
}

std::uint64_t hashFilm(const core::Film& film) {
  std::uint64_t h = 1469598103934665603ull;
  const auto add = [&h](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  add(film.rgbaBuffer().data(), film.rgbaBuffer().size() * sizeof(film.rgbaBuffer()[0]));
  add(film.transparencyBuffer().data(), film.transparencyBuffer().size() * sizeof(float));
  return h;
}

}  // namespace mfrt::testing
