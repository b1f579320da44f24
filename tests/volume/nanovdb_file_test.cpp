// NanoVDB files: `mfrt convert -o X.nvdb` (volume::convertToVdb) writes real NanoVDB, which
// reads back voxel for voxel like the .vdb of the same inputs (names, types, transform,
// background, every active value); `mfrt info` lists it; truncated or corrupted files are
// IoErrors naming the file, before NanoVDB allocates or walks anything.
#include <gtest/gtest.h>
#include <unistd.h>

#include <openvdb/openvdb.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "volume/nanovdb_file.h"
#include "volume/vdb_file_impl.h"
#include "volume/volume_convert.h"
#include "volume/volume_info.h"

namespace {

namespace fs = std::filesystem;
using namespace mfrt;

class NanoVdb : public ::testing::Test {
 protected:
  void SetUp() override {
    openvdb::initialize();
    m_dir = fs::temp_directory_path() / ("mfrt-nanovdb-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    // 6x5x4 voxels, two inputs: int16 (-> an int32 grid) and float32, zero on every third voxel.
    std::ofstream a(path("a.raw"), std::ios::binary), f(path("f.raw"), std::ios::binary);
    for (int i = 0; i < 120; ++i) {
      const std::int16_t v = std::int16_t(i % 3 == 0 ? 0 : (i - 50) * 7);
      const float w = i % 3 == 0 ? 0.0f : 0.25f * float(i) - 3.0f;
      a.write(reinterpret_cast<const char*>(&v), sizeof v);
      f.write(reinterpret_cast<const char*>(&w), sizeof w);
    }
  }
  void TearDown() override { fs::remove_all(m_dir); }
  std::string path(const std::string& name) const { return (m_dir / name).string(); }

  /// Converts one raw input (6x5x4 of `type`) into grid `name` of `output` (.vdb or .nvdb).
  void convert(const std::string& output, const std::string& name, volume::RawVoxelType type) {
    volume::ConvertOptions o;
    o.hasRawLayout = true;
    o.raw.dims = IVec3(6, 5, 4);
    o.raw.spacing = DVec3(0.5, 1.0, 2.0);
    o.raw.origin = DVec3(10.0, -3.0, 0.25);
    o.raw.type = type;
    volume::convertToVdb({{name, path(name + ".raw")}}, path(output), o);
  }

  fs::path m_dir;
};

template <class GridT>
void expectSameGrid(const openvdb::GridBase::Ptr& a, const openvdb::GridBase::Ptr& b) {
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->getName(), b->getName());
  EXPECT_EQ(a->valueType(), b->valueType());
  EXPECT_EQ(a->getGridClass(), b->getGridClass());
  EXPECT_EQ(a->transform().baseMap()->getAffineMap()->getMat4(),
            b->transform().baseMap()->getAffineMap()->getMat4());
  const auto ga = openvdb::gridConstPtrCast<GridT>(a), gb = openvdb::gridConstPtrCast<GridT>(b);
  ASSERT_TRUE(ga && gb) << a->valueType();
  EXPECT_EQ(ga->background(), gb->background());
  EXPECT_EQ(ga->activeVoxelCount(), gb->activeVoxelCount());
  EXPECT_GT(ga->activeVoxelCount(), 0u);
  const auto acc = gb->getConstAccessor();
  for (auto it = ga->cbeginValueOn(); it; ++it) {
    EXPECT_TRUE(acc.isValueOn(it.getCoord())) << it.getCoord();
    EXPECT_EQ(acc.getValue(it.getCoord()), *it) << it.getCoord();
  }
}

TEST_F(NanoVdb, ConvertWritesNanoVdbThatReadsBackVoxelForVoxel) {
  for (const char* ext : {".vdb", ".nvdb"}) {
    convert(std::string("x") + ext, "a", volume::RawVoxelType::Int16);    // an int32 grid
    convert(std::string("f") + ext, "f", volume::RawVoxelType::Float32);  // a float grid
  }
  // Real NanoVDB (magic "NanoVDB0"), not OpenVDB data under that name.
  std::ifstream in(path("x.nvdb"), std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic, 8), "NanoVDB0");
  EXPECT_TRUE(volume::isNanoVdbFile(path("x.nvdb")));
  EXPECT_FALSE(volume::isNanoVdbFile(path("x.vdb")));
  EXPECT_TRUE(volume::isNanoVdbPath("A/B.NVDB"));
  EXPECT_FALSE(volume::isNanoVdbPath("b.vdb"));

  const auto fromVdb = volume::readVdbGrids(path("x.vdb")), fromNano = volume::readVdbGrids(path("x.nvdb"));
  ASSERT_EQ(fromVdb.size(), 1u);
  ASSERT_EQ(fromNano.size(), 1u);
  expectSameGrid<openvdb::Int32Grid>(fromVdb[0], fromNano[0]);
  const auto floatVdb = volume::readVdbGrids(path("f.vdb")), floatNano = volume::readVdbGrids(path("f.nvdb"));
  ASSERT_EQ(floatNano.size(), 1u);
  expectSameGrid<openvdb::FloatGrid>(floatVdb[0], floatNano[0]);

  // `mfrt info` summarises it like the .vdb (bounds, voxel size, range, active voxels).
  const auto infoVdb = volume::readVdbInfo(path("x.vdb")), infoNano = volume::readVdbInfo(path("x.nvdb"));
  ASSERT_EQ(infoNano.size(), 1u);
  EXPECT_EQ(infoNano[0].name, "a");
  EXPECT_EQ(infoNano[0].activeVoxels, infoVdb[0].activeVoxels);
  EXPECT_EQ(infoNano[0].minValue, infoVdb[0].minValue);
  EXPECT_EQ(infoNano[0].maxValue, infoVdb[0].maxValue);
}

TEST_F(NanoVdb, TruncatedOrCorruptedFilesAreIoErrors) {
  convert("x.nvdb", "a", volume::RawVoxelType::Int16);
  std::ifstream in(path("x.nvdb"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 400u);
  const auto errorOf = [&](const std::string& data) {
    std::ofstream(path("bad.nvdb"), std::ios::binary) << data;
    try {
      volume::readVdbGrids(path("bad.nvdb"));
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no IoError");
  };
  for (std::size_t keep : {std::size_t(12), std::size_t(100), bytes.size() / 2, bytes.size() - 1}) {
    const std::string e = errorOf(bytes.substr(0, keep));
    EXPECT_NE(e.find("bad.nvdb: corrupt or truncated .nvdb file"), std::string::npos) << keep << ": " << e;
  }
  // A grid that claims more bytes than the file has: refused before the allocation.
  std::string huge = bytes;
  const std::uint64_t claim = std::uint64_t(1) << 50;
  std::memcpy(&huge[16], &claim, 8);  // gridSize of the first grid's metadata
  std::memcpy(&huge[24], &claim, 8);  // fileSize
  EXPECT_NE(errorOf(huge).find("claims"), std::string::npos) << errorOf(huge);
  // A flipped byte in the grid's data: NanoVDB's validation (checksum) fails.
  std::string flipped = bytes;
  flipped[bytes.size() - 40] = char(flipped[bytes.size() - 40] ^ 0x5a);
  EXPECT_NE(errorOf(flipped).find("bad.nvdb"), std::string::npos) << errorOf(flipped);
}

}  // namespace
