// Tests for the cell supersampling closed forms of section 5: Theorem 2's monotone refinement,
// eq. (24)'s invariant mean, and eq. (28) against the compositor on the same N samples.
#include "core/cell_partition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "core/front_to_back.h"

namespace mfrt::core {
namespace {

/// (t1, t2) pairs: the extremes the paper's bounds approach, then random ones (fixed seed).
std::vector<std::pair<double, double>> transparencyPairs() {
  std::vector<std::pair<double, double>> pairs = {{0, 1}, {1, 0}, {0, 0}, {1, 1}, {0.5, 0.5},
                                                  {1e-12, 1}, {0.3, 0.9}};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 500; ++i) pairs.emplace_back(unit(rng), unit(rng));
  return pairs;
}

TEST(CellPartition, RefiningNeverRaisesTransparency) {
  // Theorem 2 / eq. (23): T_cell(N + 1) <= T_cell(N).
  for (auto [t1, t2] : transparencyPairs()) {
    double previous = cellTransparency(t1, t2, 1);
    EXPECT_NEAR(previous, 0.5 * (t1 + t2), 1e-16);  // one sample: the midpoint
    for (int n = 2; n <= 64; ++n) {
      const double current = cellTransparency(t1, t2, n);
      EXPECT_LE(current, previous * (1 + 1e-14)) << t1 << " " << t2 << " N=" << n;
      EXPECT_GE(current, 0.0);
      previous = current;
    }
  }
}

TEST(CellPartition, ClosedFormsAtTheExtremes) {
  // t1 = 1, t2 = 0: t(k, N) = k/(N+1), so T(N) = (N! / (N+1)^N)^(1/N). Computed as
  // exp(sum ln t / N), which is within a few ulps (clang's build: 2 ulps, 1.1e-16 at 0.45).
  EXPECT_NEAR(cellTransparency(1, 0, 2), std::sqrt(2.0) / 3.0, 4e-16);
  EXPECT_NEAR(cellTransparency(1, 0, 3), std::cbrt(6.0 / 64.0), 4e-16);
  // The paper quotes T(1)/T(2) <= 1.06 as a rough bound; the extreme is 3 / (2 sqrt 2) = 1.0607.
  EXPECT_NEAR(cellTransparency(1, 0, 1) / cellTransparency(1, 0, 2), 3.0 / (2.0 * std::sqrt(2.0)),
              1e-15);
}

TEST(CellPartition, StrictlyLowerForUnequalEnds) {
  // Jensen is strict when the t(k, N) differ: refinement must actually lower T.
  EXPECT_LT(cellTransparency(0.2, 0.9, 2), cellTransparency(0.2, 0.9, 1) - 1e-3);
  // Equal ends: every sample equals the voxels, no change with N (the usual equations).
  EXPECT_NEAR(cellTransparency(0.4, 0.4, 7), 0.4, 1e-15);
}

TEST(CellPartition, MeanTransparencyIsIndependentOfN) {
  EXPECT_NE(cellSampleTransparency(0.2, 0.8, 1, 3), cellSampleTransparency(0.2, 0.8, 2, 3));
  // eq. (24): (1/N) sum_k t(k, N) = (t1 + t2) / 2 for all N >= 1.
  for (auto [t1, t2] : transparencyPairs()) {
    for (int n = 1; n <= 100; ++n) {
      // exact in real arithmetic; N additions of values <= 1 round by at most N eps
      EXPECT_NEAR(cellMeanTransparency(t1, t2, n), 0.5 * (t1 + t2), n * 2.3e-16) << n;
    }
  }
}

TEST(CellPartition, CellColorEqualsFrontToBackOnTheSameSamples) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (auto [t1, t2] : transparencyPairs()) {
    const double a1 = 1.0 - t1;
    const double a2 = 1.0 - t2;
    const DVec3 c1(unit(rng), unit(rng), unit(rng));  // voxel colours, premultiplied below
    const DVec3 c2(unit(rng), unit(rng), unit(rng));
    for (int n : {1, 2, 3, 5, 16}) {
      const DVec3 expected = cellColor(c1 * a1, a1, c2 * a2, a2, n);
      // The same N samples through the compositor: effective colour eq. (25), ln t over 1/N.
      FrontToBack acc;
      FrontToBack accFloat;
      for (int k = 1; k <= n; ++k) {
        const double w = double(k) / (n + 1);
        const DVec3 premultiplied = w * c1 * a1 + (1 - w) * c2 * a2;
        const double a = w * a1 + (1 - w) * a2;
        const double t = cellSampleTransparency(t1, t2, k, n);
        const DVec3 effective = a > 0 ? premultiplied / a : DVec3(0.0);
        const double logT = t > 0 ? std::log(t) : -std::numeric_limits<double>::infinity();
        acc.compositeLog(effective, logT / n);
        // And as a renderer would: kappa per unit cell length, held for 1/N.
        accFloat.composite(OpticalSample{Vec3(effective), -logT}, 1.0 / n);
      }
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(expected[i], acc.color()[i], 1e-14) << t1 << " " << t2 << " N=" << n;
        EXPECT_NEAR(expected[i], accFloat.color()[i], 1e-6) << t1 << " " << t2 << " N=" << n;
      }
      EXPECT_NEAR(acc.transparency(), cellTransparency(t1, t2, n), 1e-14);
    }
  }
}

TEST(CellPartition, SingleSampleIsMeanPremultipliedColour) {
  // N = 1: m = 1, g_1 = 1, so C = <c~> at the midpoint (eq. 10 with the midpoint average).
  const DVec3 c = cellColor(DVec3(0.2, 0.4, 0.0), 0.5, DVec3(0.6, 0.0, 0.3), 0.9, 1);
  EXPECT_NEAR(c.x, 0.4, 1e-15);
  EXPECT_NEAR(c.y, 0.2, 1e-15);
  EXPECT_NEAR(c.z, 0.15, 1e-15);
  EXPECT_EQ(cellColor(DVec3(1.0), 1.0, DVec3(1.0), 1.0, 0), DVec3(0.0));
  EXPECT_EQ(cellTransparency(0.1, 0.2, 0), 1.0);
}

}  // namespace
}  // namespace mfrt::core
