// volume::readVdbInfo: a file written here with OpenVDB (two grids of one name, an int32 and
// a vec3 grid) summarised with exact index and world bounds, ranges and duplicate marks.
#include "volume/volume_info.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <openvdb/openvdb.h>

#include <filesystem>
#include <fstream>

#include "core/errors.h"

namespace {

namespace fs = std::filesystem;
using namespace mfrt;

TEST(VolumeInfo, SummarisesEveryGridAndMarksDuplicates) {
  openvdb::initialize();
  const fs::path file = fs::temp_directory_path() / ("mfrt-info-" + std::to_string(::getpid()) + ".vdb");
  {
    auto a0 = openvdb::FloatGrid::create(0.0f);
    a0->setName("a");
    a0->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
    a0->tree().setValue(openvdb::Coord(1, 2, 3), 4.0f);
    a0->tree().setValue(openvdb::Coord(5, 2, 7), -1.0f);
    a0->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto a1 = openvdb::FloatGrid::create(0.0f);
    a1->setName("a");
    auto b = openvdb::Int32Grid::create(0);
    b->setName("z");  // first in the file, last by name: order must be the file's
    b->tree().setValue(openvdb::Coord(0, 0, 0), 42);
    b->insertMeta("units", openvdb::StringMetadata("mm"));
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    v->setName("v");
    v->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(3.0f, 4.0f, 0.0f));
    openvdb::io::File(file.string()).write({b, a0, a1, v});
  }
  const auto grids = volume::readVdbInfo(file.string());
  ASSERT_EQ(grids.size(), 4u);
  EXPECT_EQ(grids[0].name, "z");
  EXPECT_EQ(grids[1].name, "a");
  EXPECT_EQ(grids[2].name, "a");
  EXPECT_FALSE(grids[0].duplicateName);
  EXPECT_TRUE(grids[1].duplicateName);
  EXPECT_TRUE(grids[2].duplicateName);
  EXPECT_EQ(grids[0].valueType, "int32");
  EXPECT_EQ(grids[0].maxValue, 42.0);
  EXPECT_EQ(grids[1].valueType, "float");
  EXPECT_EQ(grids[1].activeVoxels, 2u);
  EXPECT_EQ(grids[1].indexMin, IVec3(1, 2, 3));
  EXPECT_EQ(grids[1].indexMax, IVec3(5, 2, 7));
  EXPECT_EQ(grids[1].worldBounds.lower, DVec3(0.25, 0.75, 1.25));  // cell faces: (i - 0.5) * 0.5
  EXPECT_EQ(grids[1].worldBounds.upper, DVec3(2.75, 1.25, 3.75));
  EXPECT_EQ(grids[1].voxelSize, DVec3(0.5));
  EXPECT_TRUE(grids[1].hasRange);
  EXPECT_EQ(grids[1].minValue, -1.0);
  EXPECT_EQ(grids[1].maxValue, 4.0);
  EXPECT_EQ(grids[1].gridClass, "fog volume");
  EXPECT_TRUE(grids[2].empty);
  EXPECT_FALSE(grids[2].hasRange);
  EXPECT_EQ(grids[3].maxValue, 5.0);  // |(3, 4, 0)|

  const std::string text = volume::formatVdbInfo(file.string(), grids);
  EXPECT_NE(text.find("4 grids"), std::string::npos) << text;
  EXPECT_NE(text.find("[1] a  (duplicate name, also [2]"), std::string::npos) << text;
  EXPECT_NE(text.find("[2] a  (duplicate name, also [1]"), std::string::npos) << text;
  EXPECT_NE(text.find("units: mm"), std::string::npos) << text;
  fs::remove(file);
}

TEST(VolumeInfo, MissingOrCorruptFileIsIoError) {
  EXPECT_THROW(volume::readVdbInfo("/nonexistent/x.vdb"), IoError);
  const fs::path junk = fs::temp_directory_path() / ("mfrt-info-junk-" + std::to_string(::getpid()) + ".vdb");
  std::ofstream(junk) << "not a vdb";
  EXPECT_THROW(volume::readVdbInfo(junk.string()), IoError);
  fs::remove(junk);
}

}  // namespace
