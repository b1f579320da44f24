// Block ranges are conservative: every voxel value lies in its block's range, for random
// sparse grids (with inactive voxels inside leaves and tiles) and for a procedural field.
#include "volume/block_ranges.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <filesystem>
#include <map>
#include <random>
#include <tuple>

#include "volume/volume.h"

namespace mfrt::volume {
namespace {

TEST(BlockRanges, EveryVoxelValueLiesInItsBlockRange) {
  openvdb::initialize();
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> coord(-40, 40);
  std::uniform_real_distribution<float> value(-3.0f, 7.0f);
  auto grid = openvdb::FloatGrid::create(0.25f);
  grid->setName("random");
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.3));
  auto acc = grid->getAccessor();
  for (int i = 0; i < 3000; ++i) acc.setValue(openvdb::Coord(coord(rng), coord(rng), coord(rng)), value(rng));
  // An inactive voxel with a non-background value inside an active leaf.
  acc.setValueOff(openvdb::Coord(1, 1, 1), 9.0f);
  // A tile of level 2 (128^3 voxels: 4096 blocks).
  grid->tree().addTile(2, openvdb::Coord(256, 0, 0), -2.0f, true);
  const std::string path = (std::filesystem::temp_directory_path() / "mfrt-block-ranges.vdb").string();
  openvdb::io::File(path).write({grid});

  FieldDesc d;
  d.name = "random";
  d.file = path;
  d.grid = "random";
  const std::shared_ptr<const Volume> volume = makeSingleFieldVolume(d);
  const std::shared_ptr<const BlockRanges> ranges = computeBlockRanges(*volume);
  std::filesystem::remove(path);
  ASSERT_EQ(ranges->fieldCount, 1u);
  EXPECT_FALSE(ranges->incomplete);
  EXPECT_EQ(ranges->background[0], 0.25f);
  std::map<std::tuple<int, int, int>, Vec2> byOrigin;
  for (std::size_t b = 0; b < ranges->origins.size(); ++b)
    byOrigin[{ranges->origins[b].x, ranges->origins[b].y, ranges->origins[b].z}] = ranges->ranges[b];
  EXPECT_GT(byOrigin.size(), 4096u);  // leaves plus the tile's 16^3 blocks
  const auto rangeAt = [&](const openvdb::Coord& c) {
    const auto key = std::make_tuple(c.x() & ~7, c.y() & ~7, c.z() & ~7);
    const auto it = byOrigin.find(key);
    return it == byOrigin.end() ? Vec2(0.25f) : it->second;
  };
  for (auto it = grid->tree().cbeginLeaf(); it; ++it)
    for (auto v = it->cbeginValueAll(); v; ++v) {
      const Vec2 r = rangeAt(v.getCoord());
      ASSERT_LE(r.x, *v);
      ASSERT_GE(r.y, *v);
    }
  const Vec2 inTile = rangeAt(openvdb::Coord(300, 50, 100));
  EXPECT_EQ(inTile, Vec2(-2.0f));
  EXPECT_LE(rangeAt(openvdb::Coord(1, 1, 1)).x, 9.0f);
  EXPECT_GE(rangeAt(openvdb::Coord(1, 1, 1)).y, 9.0f);
}

TEST(BlockRanges, RealSmokeGridIsCoveredVoxelByVoxel) {
  const std::string path = std::string(MFRT_SHARED_DATA_DIR) + "/vdb/smoke.vdb";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "needs ../shared/data/vdb/smoke.vdb (not shipped with mfrt)";
  FieldDesc d;
  d.name = "density";
  d.file = path;
  d.grid = "density";
  const std::shared_ptr<const BlockRanges> ranges = computeBlockRanges(*makeSingleFieldVolume(d));
  std::map<std::tuple<int, int, int>, Vec2> byOrigin;
  for (std::size_t b = 0; b < ranges->origins.size(); ++b)
    byOrigin[{ranges->origins[b].x, ranges->origins[b].y, ranges->origins[b].z}] = ranges->ranges[b];
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
  ASSERT_TRUE(grid);
  std::size_t checked = 0;
  for (auto leaf = grid->tree().cbeginLeaf(); leaf; ++leaf)
    for (auto v = leaf->cbeginValueAll(); v; ++v) {
      const openvdb::Coord c = v.getCoord();
      const auto it = byOrigin.find({c.x() & ~7, c.y() & ~7, c.z() & ~7});
      ASSERT_NE(it, byOrigin.end());
      ASSERT_LE(it->second.x, *v);
      ASSERT_GE(it->second.y, *v);
      ++checked;
    }
  EXPECT_GT(checked, 1000000u);  // every voxel of the 3,117 leaves
}

TEST(BlockRanges, IndexToWorldMatchesTheGridTransform) {
  FieldDesc d;
  d.name = "box";
  ProceduralDesc p;
  p.kind = ProceduralDesc::Kind::Box;
  p.voxelSize = 0.5;
  p.lower = DVec3(-1.0);
  p.upper = DVec3(1.0);
  d.procedural = p;
  const std::shared_ptr<const BlockRanges> ranges = computeBlockRanges(*makeSingleFieldVolume(d));
  const DVec4 w = ranges->indexToWorld * DVec4(2.0, -4.0, 6.0, 1.0);
  EXPECT_DOUBLE_EQ(w.x, 1.0);
  EXPECT_DOUBLE_EQ(w.y, -2.0);
  EXPECT_DOUBLE_EQ(w.z, 3.0);
  for (const Vec2& r : ranges->ranges) EXPECT_LE(r.y, 1.0f);
}

}  // namespace
}  // namespace mfrt::volume
