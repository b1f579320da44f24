// The k-d brick decomposition of data-parallel rendering (core/kd_decomposition.h): balance on
// exact weights, bricks covering every block once, and visibility orders.
#include "core/kd_decomposition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

using namespace mfrt;
using mfrt::core::KdBrick;
using mfrt::core::KdDecomposition;
using mfrt::core::WeightedBlock;

namespace {
std::vector<WeightedBlock> row(int count, std::uint64_t weight) {
  std::vector<WeightedBlock> b;
  for (int i = 0; i < count; ++i) b.push_back({IVec3(8 * i, 0, 0), weight});
  return b;
}
bool inside(const KdBrick& b, const IVec3& v) {
  return v.x >= b.lower.x && v.x < b.upper.x && v.y >= b.lower.y && v.y < b.upper.y && v.z >= b.lower.z &&
         v.z < b.upper.z;
}
}  // namespace

TEST(KdDecomposition, EqualBlocksSplitEvenly) {
  for (int parts : {1, 2, 3, 4, 8}) {
    const KdDecomposition kd = KdDecomposition::build(row(24, 512), 8, parts);
    ASSERT_EQ(kd.bricks().size(), std::size_t(parts));
    std::uint64_t total = 0;
    for (const KdBrick& b : kd.bricks()) {
      EXPECT_EQ(b.weight, 512u * 24u / parts) << parts;  // 24 blocks divide by 1, 2, 3, 4, 8
      total += b.weight;
    }
    EXPECT_EQ(total, 512u * 24u);
    EXPECT_DOUBLE_EQ(kd.imbalance(), 1.0);
  }
}

TEST(KdDecomposition, EveryBlockInExactlyOneBrickAndAllSpaceCovered) {
  std::vector<WeightedBlock> blocks;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 7; ++x) blocks.push_back({IVec3(8 * x, 8 * y - 16, 8 * z), std::uint64_t(1 + x * y + z)});
  const KdDecomposition kd = KdDecomposition::build(blocks, 8, 5);
  for (const WeightedBlock& b : blocks) {
    int owners = 0;
    for (const KdBrick& k : kd.bricks()) owners += inside(k, b.origin) && inside(k, b.origin + IVec3(7));
    EXPECT_EQ(owners, 1);
  }
  for (const IVec3 far : {IVec3(-1000, 5, 3), IVec3(1000, -1000, 1000), IVec3(3, 3, 3)}) {
    int owners = 0;
    for (const KdBrick& k : kd.bricks()) owners += inside(k, far);
    EXPECT_EQ(owners, 1);
  }
}

TEST(KdDecomposition, InputOrderDoesNotMatter) {
  std::vector<WeightedBlock> blocks = row(10, 1);
  for (std::size_t i = 0; i < blocks.size(); ++i) blocks[i].weight = 1 + i * i;
  const KdDecomposition a = KdDecomposition::build(blocks, 8, 3);
  std::reverse(blocks.begin(), blocks.end());
  const KdDecomposition b = KdDecomposition::build(blocks, 8, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a.bricks()[i].lower, b.bricks()[i].lower);
    EXPECT_EQ(a.bricks()[i].upper, b.bricks()[i].upper);
  }
}

TEST(KdDecomposition, VisibilityOrderPutsTheEyesSideFirst) {
  const KdDecomposition kd = KdDecomposition::build(row(4, 1), 8, 4);  // bricks along x
  const std::vector<int> fromLeft = kd.orderFromPoint(DVec3(-100, 0, 0));
  const std::vector<int> fromRight = kd.orderFromPoint(DVec3(100, 0, 0));
  ASSERT_EQ(fromLeft.size(), 4u);
  for (std::size_t i = 0; i + 1 < 4; ++i) {
    EXPECT_LT(kd.bricks()[fromLeft[i]].lower.x, kd.bricks()[fromLeft[i + 1]].lower.x);
    EXPECT_GT(kd.bricks()[fromRight[i]].lower.x, kd.bricks()[fromRight[i + 1]].lower.x);
  }
  EXPECT_EQ(kd.orderAlong(DVec3(1, 0, 0)), fromLeft);
  EXPECT_EQ(kd.orderAlong(DVec3(-1, 0, 0)), fromRight);
}

TEST(KdDecomposition, MoreRanksThanBlocksGivesEmptyBricks) {
  const KdDecomposition kd = KdDecomposition::build(row(2, 3), 8, 4);
  ASSERT_EQ(kd.bricks().size(), 4u);
  std::uint64_t total = 0;
  for (const KdBrick& b : kd.bricks()) total += b.weight;
  EXPECT_EQ(total, 6u);
}
