// The two classification orders of section 3 for one sample, plus the mixed order
// label fields need. Classify-then-interpolate averages opacity-weighted colour c~ = c a
// and a over the neighbourhood (Theorem 1, eq. 10); interpolate-then-classify decodes the
// averaged fields. Templates over neighbourhood size and the decode callable, so an
// 8-voxel trilinear or a 2-voxel 1D cell inlines the decoder with no virtual call.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/math.h"

namespace mfrt::volume {

/// The voxels around one sample and their interpolation measure p_s(i), eq. (11).
/// Weights are non-negative and sum to 1 (trilinear weights do); not checked per sample.
template <std::size_t kVoxels, std::size_t kSlots = 4, class Weight = float>
struct Neighbourhood {
  std::array<std::array<float, kSlots>, kVoxels> fields{};  ///< voxel i's F0..F(kSlots-1)
  std::array<Weight, kVoxels> weights{};                    ///< p_s(i), dimensionless
};

/// A classified sample: interpolated opacity-weighted colour and opacity, and eq. (25).
struct ClassifiedSample {
  DVec3 premultiplied{0.0};  ///< <c~> = <c a>, eq. (10); straight colour times opacity
  double alpha = 0.0;        ///< <a>, opacity per the scene's reference length
  DVec3 color{0.0};          ///< effective colour <c~>/<a>, eq. (25); 0 where <a> = 0
};

/// Eq. (25): <c~>/<a>, 0 where <a> = 0; clamped to [0, 1] against rounding.
inline DVec3 effectiveColor(const DVec3& premultiplied, double alpha) {
  if (!(alpha > 0.0)) return DVec3(0.0);
  return glm::clamp(premultiplied / alpha, 0.0, 1.0);
}

/// A sample from one straight rgba (interpolate-then-classify, or a single voxel).
inline ClassifiedSample fromStraightRgba(const Vec4& rgba) {
  ClassifiedSample s;
  s.alpha = rgba.a;
  s.premultiplied = DVec3(rgba) * s.alpha;
  s.color = s.alpha > 0.0 ? DVec3(rgba) : DVec3(0.0);
  return s;
}

/// Classify then interpolate: decode every voxel with non-zero weight, then average
/// c~ = c a and a, eq. (10); accumulated in double. decode: Vec4(const float* fields).
template <std::size_t kVoxels, std::size_t kSlots, class Weight, class Decode>
inline ClassifiedSample classifyThenInterpolate(
    const Neighbourhood<kVoxels, kSlots, Weight>& n, const Decode& decode) {
  ClassifiedSample s;
  for (std::size_t i = 0; i < kVoxels; ++i) {
    const double w = static_cast<double>(n.weights[i]);
    if (w == 0.0) continue;  // outside the support: may be unloaded padding
    const Vec4 rgba = decode(n.fields[i].data());
    const double a = rgba.a;
    s.premultiplied += w * a * DVec3(rgba);
    s.alpha += w * a;
  }
  s.color = effectiveColor(s.premultiplied, s.alpha);
  return s;
}

/// Per-field weighted average of the voxels' field values (accumulated in double).
template <std::size_t kVoxels, std::size_t kSlots, class Weight>
inline std::array<float, kSlots> interpolateFields(
    const Neighbourhood<kVoxels, kSlots, Weight>& n) {
  std::array<double, kSlots> sum{};
  for (std::size_t i = 0; i < kVoxels; ++i) {
    const double w = static_cast<double>(n.weights[i]);
    if (w == 0.0) continue;
    for (std::size_t f = 0; f < kSlots; ++f) sum[f] += w * n.fields[i][f];
  }
  std::array<float, kSlots> out{};
  for (std::size_t f = 0; f < kSlots; ++f) out[f] = static_cast<float>(sum[f]);
  return out;
}

/// Index of the highest-weight voxel (the first of equal maxima): the representative a
/// label field is read from, since averaged labels are meaningless.
template <std::size_t kVoxels, std::size_t kSlots, class Weight>
inline std::size_t nearestVoxel(const Neighbourhood<kVoxels, kSlots, Weight>& n) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < kVoxels; ++i) {
    if (n.weights[i] > n.weights[best]) best = i;
  }
  return best;
}

/// Interpolate then classify: decode the interpolated field values (section 5).
template <std::size_t kVoxels, std::size_t kSlots, class Weight, class Decode>
inline ClassifiedSample interpolateThenClassify(
    const Neighbourhood<kVoxels, kSlots, Weight>& n, const Decode& decode) {
  const std::array<float, kSlots> f = interpolateFields(n);
  return fromStraightRgba(decode(f.data()));
}

/// Mixed: slots whose bit is set in `nearestSlots` (bit i = slot F_i, e.g. labels) take
/// the nearest voxel's value, the others are interpolated; then decode once.
template <std::size_t kVoxels, std::size_t kSlots, class Weight, class Decode>
inline ClassifiedSample classifyMixed(const Neighbourhood<kVoxels, kSlots, Weight>& n,
                                      std::uint32_t nearestSlots, const Decode& decode) {
  std::array<float, kSlots> f = interpolateFields(n);
  const std::size_t k = nearestVoxel(n);
  for (std::size_t i = 0; i < kSlots; ++i) {
    if (nearestSlots & (std::uint32_t{1} << i)) f[i] = n.fields[k][i];
  }
  return fromStraightRgba(decode(f.data()));
}

/// Trilinear weights of the 8 cell corners for fractional position `u` in [0, 1]^3 (voxel
/// units from corner 0); corner index i = x + 2y + 4z with x, y, z in {0, 1}.
inline std::array<float, 8> trilinearWeights(const Vec3& u) {
  std::array<float, 8> w{};
  for (int i = 0; i < 8; ++i) {
    const float wx = (i & 1) ? u.x : 1.0f - u.x;
    const float wy = (i & 2) ? u.y : 1.0f - u.y;
    const float wz = (i & 4) ? u.z : 1.0f - u.z;
    w[static_cast<std::size_t>(i)] = wx * wy * wz;
  }
  return w;
}

}  // namespace mfrt::volume
