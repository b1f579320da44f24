// Film comparisons shared by the test suites: the bit-identity checks that tiles, thread
// counts, kernels and skipping modes must pass, in one place (they were written three times).
#pragma once

#include <cstdint>

#include "core/film.h"

namespace mfrt::testing {

/// True when `a` and `b` have the same size and bit-identical RGBA and T buffers.
bool identicalFilms(const core::Film& a, const core::Film& b);
/// GoogleTest assertion: same size, and at every pixel the same RGBA and T (reports the
/// first differing pixel). Use as ASSERT_NO_FATAL_FAILURE(expectSameFilm(a, b)) or plain.
void expectSameFilm(const core::Film& a, const core::Film& b);
/// FNV-1a over a film's RGBA and T buffers, bit for bit.
std::uint64_t hashFilm(const core::Film& film);

}  // namespace mfrt::testing
