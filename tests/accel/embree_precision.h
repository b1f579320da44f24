// What an Embree hit distance is entitled to. Embree intersects in float: the ray origin,
// direction and vertices are rounded to float, the ray-triangle test (Moeller-Trumbore /
// Pluecker form: a few products and sums) rounds each step, and the final t = T / den uses a
// reciprocal whose refinement differs per ISA (SSE4.2, AVX, AVX2 and AVX-512 kernels give
// t one or two ulps apart; e.g. 2.5 on AVX-512, 2.4999998 on AVX2). The bound below allows
// 8 float epsilons of the largest magnitude entering the computation: well above that
// rounding, and far below any wrong answer a test looks for (a wrong primitive, a miss, a hit
// off the surface by a fraction of the scene).
#pragma once

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace mfrt::testutil {

/// Absolute tolerance of an Embree hit distance near `t` when coordinates up to `scale`
/// (ray origin and vertex magnitudes, world units) enter the test.
inline double embreeDistanceTolerance(double t, double scale = 0.0) {
  return 8.0 * double(FLT_EPSILON) * std::max({std::abs(t), std::abs(scale), 1.0});
}

}  // namespace mfrt::testutil
