// Bricks (volume/brick_grid.h) against NanoVDB's cached trilinear sampler on the same grid:
// the same bits at every probe, across leaves, leaf borders, tiles of other values at two
// tree levels, a non-zero background, negative coordinates, far and non-finite points.
#include <gtest/gtest.h>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/SampleFromVoxels.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "volume/brick_grid.h"
#include "volume/volume_impl.h"

namespace mfrt::volume {
namespace {

std::uint32_t bitsOf(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// A sparse grid with everything the table must get right.
openvdb::FloatGrid::Ptr awkwardGrid() {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.25f);  // non-zero background
  auto acc = grid->getAccessor();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 3.0f);
  // Scattered voxels across negative and positive coordinates (leaves with inactive voxels).
  for (int n = 0; n < 3000; ++n) {
    const openvdb::Coord c(int(u(rng) * 20) - 13, int(u(rng) * 17) - 9, int(u(rng) * 23) - 30);
    acc.setValue(c, u(rng));
  }
  // A dense ball: many neighbouring leaves.
  for (int z = 30; z < 50; ++z)
    for (int y = -20; y < 0; ++y)
      for (int x = 10; x < 30; ++x) acc.setValue(openvdb::Coord(x, y, z), float(x * 0.1 - y * 0.05 + z * 0.01));
  // Tiles: one leaf-sized (level 1) and one 128^3 (level 2), with values unlike the background,
  // one of them touching a leaf; an inactive tile of another value.
  grid->tree().addTile(1, openvdb::Coord(64, 0, 0), 2.0f, true);
  grid->tree().addTile(1, openvdb::Coord(72, 0, 0), 3.0f, false);
  grid->tree().addTile(2, openvdb::Coord(-256, 128, 0), -1.5f, true);
  acc.setValue(openvdb::Coord(80, 3, 4), 9.0f);
  return grid;
}

TEST(BrickGrid, TrilinearSamplesAreBitIdenticalToNanoVdb) {
  const auto grid = awkwardGrid();
  const auto bricks = BrickGrid::build(*grid, std::size_t{1} << 30);
  ASSERT_TRUE(bricks);
  EXPECT_GT(bricks->brickCount(), 10u);
  const auto handle = nanovdb::openToNanoVDB(*grid);
  auto nanoAcc = handle.grid<float>()->getAccessor();
  auto sampler = nanovdb::createSampler<1>(nanoAcc);

  std::mt19937 rng(11);
  std::size_t compared = 0, differing = 0;
  const auto probe = [&](double x, double y, double z) {
    const float a = bricks->sample(x, y, z);
    const float b = sampler(nanovdb::Vec3d(x, y, z));
    ++compared;
    if (bitsOf(a) != bitsOf(b)) {
      if (++differing < 10) ADD_FAILURE() << "at (" << x << ", " << y << ", " << z << "): bricks " << a << ", NanoVDB " << b;
    }
  };
  // Random points over boxes around each feature, and points exactly on voxel and block faces.
  const double boxes[][6] = {{-20, -15, -40, 60, 60, 40},  {5, -25, 25, 35, 5, 55},
                             {55, -8, -8, 90, 16, 16},      {-270, 120, -10, -100, 270, 140},
                             {-300, -300, -300, 300, 300, 300}};
  for (const auto& b : boxes) {
    std::uniform_real_distribution<double> ux(b[0], b[3]), uy(b[1], b[4]), uz(b[2], b[5]);
    for (int n = 0; n < 40000; ++n) probe(ux(rng), uy(rng), uz(rng));
    std::uniform_int_distribution<int> ix{int(b[0]), int(b[3])}, iy{int(b[1]), int(b[4])}, iz{int(b[2]), int(b[5])};
    for (int n = 0; n < 5000; ++n) probe(ix(rng), iy(rng) + 0.5, iz(rng));
  }
  for (int x = -17; x <= 90; ++x) probe(x - 1e-9, 7.999999999, -0.5);  // just below block faces
  for (int x = -17; x <= 90; ++x) probe(double(x), -0.0, 0.0);           // integral, signed zero
  EXPECT_EQ(differing, 0u) << "of " << compared;
}

TEST(BrickGrid, CellCornersAreTheAccessorsValues) {
  const auto grid = awkwardGrid();
  const auto bricks = BrickGrid::build(*grid, std::size_t{1} << 30);
  ASSERT_TRUE(bricks);
  auto acc = grid->getConstAccessor();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-270.0, 100.0), uy(-30.0, 270.0), uz(-40.0, 140.0);
  int differing = 0;
  for (int n = 0; n < 100000; ++n) {
    const double x = ux(rng), y = uy(rng), z = uz(rng);
    float c[8];
    bricks->cellCorners(x, y, z, c);
    const openvdb::Coord base(int(std::floor(x)), int(std::floor(y)), int(std::floor(z)));
    for (int i = 0; i < 8; ++i)
      differing += bitsOf(c[i]) != bitsOf(acc.getValue(base.offsetBy(i & 1, (i >> 1) & 1, i >> 2)));
  }
  EXPECT_EQ(differing, 0);
}

TEST(BrickGrid, IntegerFieldsStoreTheirMaskedReads) {
  openvdb::initialize();
  auto grid = openvdb::Int64Grid::create(0x0300);
  auto acc = grid->getAccessor();
  std::mt19937 rng(9);
  std::uniform_int_distribution<std::int64_t> value(0, 0xFFFF);
  std::uniform_int_distribution<int> coord(-40, 40);
  for (int n = 0; n < 4000; ++n) acc.setValue(openvdb::Coord(coord(rng), coord(rng), coord(rng)), value(rng));
  grid->tree().addTile(1, openvdb::Coord(64, 0, 0), 0x1234, true);
  MaskedField high;
  high.mask = 0xFF00;
  high.shift = 8;
  for (const std::optional<MaskedField>& mask : {std::optional<MaskedField>{}, std::optional<MaskedField>{high}}) {
    const auto bricks = BrickGrid::build(*grid, mask, std::size_t{1} << 30);
    ASSERT_TRUE(bricks);
    auto read = grid->getConstAccessor();
    std::uniform_real_distribution<double> u(-50.0, 80.0);
    int differing = 0;
    for (int n = 0; n < 50000; ++n) {
      const double x = u(rng), y = u(rng), z = u(rng);
      float c[8];
      bricks->cellCorners(x, y, z, c);
      const openvdb::Coord base(int(std::floor(x)), int(std::floor(y)), int(std::floor(z)));
      for (int i = 0; i < 8; ++i)
        differing += bitsOf(c[i]) != bitsOf(integerFieldValue(read.getValue(base.offsetBy(i & 1, (i >> 1) & 1, i >> 2)), mask));
    }
    EXPECT_EQ(differing, 0) << (mask ? "masked" : "plain");
  }
}

TEST(BrickGrid, FarAndNonFinitePointsReadTheBackground) {
  const auto grid = awkwardGrid();
  const auto bricks = BrickGrid::build(*grid, std::size_t{1} << 30);
  ASSERT_TRUE(bricks);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double v : {1e300, -1e300, 3e9, -3e9, nan, inf, -inf}) {
    EXPECT_EQ(bricks->sample(v, 0.0, 0.0), 0.25f) << v;
    EXPECT_EQ(bricks->sample(0.0, v, 0.0), 0.25f) << v;
    EXPECT_EQ(bricks->sample(0.0, 0.0, v), 0.25f) << v;
  }
}

TEST(BrickGrid, EmptyGridAndBudget) {
  openvdb::initialize();
  auto empty = openvdb::FloatGrid::create(0.5f);
  const auto none = BrickGrid::build(*empty, std::size_t{1} << 20);
  ASSERT_TRUE(none);
  EXPECT_EQ(none->brickCount(), 0u);
  EXPECT_EQ(none->sample(1.5, -2.5, 3.5), 0.5f);
  // Over budget: null, so the caller reads NanoVDB instead.
  EXPECT_FALSE(BrickGrid::build(*awkwardGrid(), 1024));
}

}  // namespace
}  // namespace mfrt::volume
