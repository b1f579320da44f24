// volume::convertToVdb: raw and NIfTI inputs written by the test itself (NIfTI through the
// same nifti library), converted, and read back with OpenVDB: values, sparsity, spacing,
// byte order, the NIfTI sform/qform as the grid transform, and the error cases.
#include "volume/volume_convert.h"

#include <gtest/gtest.h>
#include <nifti2_io.h>
#include <unistd.h>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/errors.h"

namespace {

namespace fs = std::filesystem;
using namespace mfrt;
using volume::ConvertInput;
using volume::ConvertOptions;
using volume::RawVoxelType;

class Convert : public ::testing::Test {
 protected:
  void SetUp() override {
    openvdb::initialize();
    m_dir = fs::temp_directory_path() /
            ("mfrt-convert-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }
  std::string path(const std::string& name) const { return (m_dir / name).string(); }

  /// Writes `values` as `T` in the given byte order.
  template <typename T>
  std::string writeRaw(const std::string& name, const std::vector<T>& values, bool bigEndian) {
    std::ofstream out(path(name), std::ios::binary);
    const std::uint16_t one = 1;
    const bool hostBig = *reinterpret_cast<const unsigned char*>(&one) == 0;
    for (T v : values) {
      unsigned char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));
      if (bigEndian != hostBig) std::reverse(b, b + sizeof(T));
      out.write(reinterpret_cast<const char*>(b), sizeof(T));
    }
    return path(name);
  }

  static openvdb::GridBase::Ptr readGrid(const std::string& file, const std::string& name) {
    openvdb::io::File f(file);
    f.open();
    openvdb::GridBase::Ptr g = f.readGrid(name);
    f.close();
    return g;
  }

  fs::path m_dir;
};

// 5x4x3 int16 with a known pattern: zero on every third voxel (background).
std::vector<std::int16_t> pattern(int n) {
  std::vector<std::int16_t> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[std::size_t(i)] = std::int16_t(i % 3 == 0 ? 0 : (i - 30) * 100);
  return v;
}

ConvertOptions rawOptions(IVec3 dims, RawVoxelType type, bool bigEndian, DVec3 spacing) {
  ConvertOptions o;
  o.hasRawLayout = true;
  o.raw.dims = dims;
  o.raw.type = type;
  o.raw.bigEndian = bigEndian;
  o.raw.spacing = spacing;
  return o;
}

TEST_F(Convert, RawRoundTripBothByteOrders) {
  const IVec3 dims(5, 4, 3);
  const auto values = pattern(60);
  for (bool big : {false, true}) {
    const std::string in = writeRaw(big ? "a_be.raw" : "a_le.raw", values, big);
    ConvertOptions o = rawOptions(dims, RawVoxelType::Int16, big, DVec3(0.5, 1.0, 2.0));
    o.raw.origin = DVec3(10.0, 20.0, 30.0);
    o.raw.units = "mm";
    const auto report = volume::convertToVdb({{"ct", in}}, path("a.vdb"), o);
    ASSERT_EQ(report.size(), 1u);
    EXPECT_EQ(report[0].valueType, "int32");

    auto grid = openvdb::gridPtrCast<openvdb::Int32Grid>(readGrid(path("a.vdb"), "ct"));
    ASSERT_TRUE(grid) << "expected an Int32Grid";
    EXPECT_EQ(grid->background(), 0);
    auto acc = grid->getConstAccessor();
    std::uint64_t nonZero = 0;
    for (int z = 0, n = 0; z < dims.z; ++z)
      for (int y = 0; y < dims.y; ++y)
        for (int x = 0; x < dims.x; ++x, ++n) {
          const openvdb::Coord c(x, y, z);
          EXPECT_EQ(acc.getValue(c), values[std::size_t(n)]) << "voxel " << c;
          EXPECT_EQ(acc.isValueOn(c), values[std::size_t(n)] != 0) << "voxel " << c;
          nonZero += values[std::size_t(n)] != 0;
        }
    EXPECT_EQ(grid->activeVoxelCount(), nonZero);
    EXPECT_EQ(report[0].activeVoxels, nonZero);
    EXPECT_EQ(grid->voxelSize(), openvdb::Vec3d(0.5, 1.0, 2.0));
    EXPECT_TRUE(grid->indexToWorld(openvdb::Vec3d(2, 3, 1)).eq(openvdb::Vec3d(11.0, 23.0, 32.0)));
    EXPECT_EQ(grid->metaValue<std::string>("units"), "mm");
    EXPECT_EQ(grid->metaValue<std::string>("source_file"), in);
    EXPECT_EQ(grid->metaValue<std::string>("source_format"), big ? "raw int16be" : "raw int16le");
  }
  // Nothing but the output is left in the folder (the temporary file was renamed).
  int files = 0;
  for (auto& e : fs::directory_iterator(m_dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 3);
}

TEST_F(Convert, RawFloatAndBackgroundOption) {
  const std::vector<float> values = {7.0f, 0.0f, 1.5f, 7.0f, -2.25f, 7.0f, 7.0f, 3.0f};
  const std::string in = writeRaw("f.raw", values, true);
  ConvertOptions o = rawOptions(IVec3(2, 2, 2), RawVoxelType::Float32, true, DVec3(1.0));
  o.background = 7.0;
  volume::convertToVdb({{"f", in}}, path("f.vdb"), o);
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(readGrid(path("f.vdb"), "f"));
  ASSERT_TRUE(grid) << "float input should give a FloatGrid";
  EXPECT_EQ(grid->background(), 7.0f);
  EXPECT_EQ(grid->activeVoxelCount(), 4u);  // 0, 1.5, -2.25, 3
  EXPECT_EQ(grid->tree().getValue(openvdb::Coord(0, 0, 1)), -2.25f);  // n = x + 2y + 4z = 4
  EXPECT_FALSE(grid->tree().isValueOn(openvdb::Coord(0, 0, 0)));
  EXPECT_TRUE(grid->tree().isValueOn(openvdb::Coord(1, 0, 0)));  // 0 is data here, not background
}

TEST_F(Convert, IntegerInputsAsFloatWithFlag) {
  const std::vector<std::uint8_t> values = {0, 10, 255, 0};
  const std::string in = writeRaw("u.raw", values, false);
  ConvertOptions o = rawOptions(IVec3(4, 1, 1), RawVoxelType::UInt8, false, DVec3(1.0));
  o.forceFloat = true;
  const auto report = volume::convertToVdb({{"u", in}}, path("u.vdb"), o);
  EXPECT_EQ(report[0].valueType, "float");
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(readGrid(path("u.vdb"), "u"));
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->tree().getValue(openvdb::Coord(2, 0, 0)), 255.0f);
  EXPECT_EQ(grid->activeVoxelCount(), 2u);
}

/// Writes a small int16 NIfTI-1 through the nifti library, with the given sform/qform codes.
/// Voxel (i, j, k) holds i + 10 j + 100 k (so voxel (0,0,0) is background).
nifti_image* makeNifti(const std::string& file, int sformCode, int qformCode) {
  const std::int64_t dims[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  nifti_image* nim = nifti_make_new_nim(dims, NIFTI_TYPE_INT16, 1);
  auto* data = static_cast<std::int16_t*>(nim->data);
  for (int k = 0, n = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) data[n++] = std::int16_t(i + 10 * j + 100 * k);
  nim->dx = nim->pixdim[1] = 1.5;
  nim->dy = nim->pixdim[2] = 2.0;
  nim->dz = nim->pixdim[3] = 3.0;
  nim->xyz_units = NIFTI_UNITS_MM;
  // qform: 90 degrees about z (quaternion (cos 45, 0, 0, sin 45)), an offset, qfac -1.
  nim->qform_code = qformCode;
  nim->quatern_b = 0.0;
  nim->quatern_c = 0.0;
  nim->quatern_d = std::sqrt(0.5);
  nim->qoffset_x = -5.0;
  nim->qoffset_y = 7.0;
  nim->qoffset_z = 1.0;
  nim->qfac = -1.0;
  nim->qto_xyz = nifti_quatern_to_dmat44(nim->quatern_b, nim->quatern_c, nim->quatern_d,
                                         nim->qoffset_x, nim->qoffset_y, nim->qoffset_z, nim->dx,
                                         nim->dy, nim->dz, nim->qfac);
  // sform: a sheared, non-orthogonal matrix unlike the qform.
  nim->sform_code = sformCode;
  const double s[4][4] = {{1.5, 0.2, 0.0, -20.0}, {0.0, -2.0, 0.3, 40.0}, {0.1, 0.0, 3.0, -60.0},
                          {0.0, 0.0, 0.0, 1.0}};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = s[r][c];
  if (nifti_set_filenames(nim, file.c_str(), 0, 1) != 0) return nim;
  nifti_image_write(nim);
  return nim;
}

openvdb::Vec3d applyNifti(const nifti_dmat44& m, double i, double j, double k) {
  openvdb::Vec3d out;
  for (int r = 0; r < 3; ++r) out[r] = m.m[r][0] * i + m.m[r][1] * j + m.m[r][2] * k + m.m[r][3];
  return out;
}

TEST_F(Convert, NiftiSformWinsAndGivesWorldPositions) {
  const std::string file = path("s.nii.gz");
  nifti_image* nim = makeNifti(file, NIFTI_XFORM_SCANNER_ANAT, NIFTI_XFORM_ALIGNED_ANAT);
  const nifti_dmat44 sform = nim->sto_xyz;
  nifti_image_free(nim);
  ASSERT_TRUE(fs::exists(file));

  const auto report = volume::convertToVdb({{"t1", file}}, path("s.vdb"), ConvertOptions{});
  EXPECT_EQ(report[0].transformSource, "sform");
  EXPECT_EQ(report[0].dims, IVec3(4, 3, 2));
  EXPECT_EQ(report[0].activeVoxels, 23u);  // all but voxel (0,0,0)
  auto grid = openvdb::gridPtrCast<openvdb::Int32Grid>(readGrid(path("s.vdb"), "t1"));
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->tree().getValue(openvdb::Coord(3, 2, 1)), 123);
  for (const openvdb::Vec3d& ijk : {openvdb::Vec3d(0, 0, 0), openvdb::Vec3d(3, 2, 1), openvdb::Vec3d(1, 0, 1)}) {
    const openvdb::Vec3d expect = applyNifti(sform, ijk.x(), ijk.y(), ijk.z());
    const openvdb::Vec3d got = grid->indexToWorld(ijk);
    EXPECT_TRUE(got.eq(expect, 1e-5)) << "voxel " << ijk << ": " << got << " vs " << expect;
  }
  EXPECT_EQ(grid->metaValue<std::string>("units"), "mm");
  EXPECT_EQ(grid->metaValue<std::string>("source_transform"), "sform");
}

TEST_F(Convert, NiftiQformWhenNoSform) {
  const std::string file = path("q.nii");
  nifti_image* nim = makeNifti(file, 0, NIFTI_XFORM_SCANNER_ANAT);
  const nifti_dmat44 qform = nim->qto_xyz;
  nifti_image_free(nim);

  const auto report = volume::convertToVdb({{"t1", file}}, path("q.vdb"), ConvertOptions{});
  EXPECT_EQ(report[0].transformSource, "qform");
  auto grid = readGrid(path("q.vdb"), "t1");
  // 90 degrees about z with qfac -1: i -> +y, j -> -x, k -> -z, spacing 1.5, 2, 3.
  const openvdb::Vec3d got = grid->indexToWorld(openvdb::Vec3d(3, 2, 1));
  EXPECT_TRUE(got.eq(applyNifti(qform, 3, 2, 1), 1e-5)) << got;
  EXPECT_TRUE(got.eq(openvdb::Vec3d(-5.0 - 2 * 2.0, 7.0 + 3 * 1.5, 1.0 - 3.0), 1e-5)) << got;
  EXPECT_TRUE(grid->voxelSize().eq(openvdb::Vec3d(1.5, 2.0, 3.0), 1e-6));
}

TEST_F(Convert, SeveralInputsBecomeSeveralGrids) {
  nifti_image_free(makeNifti(path("a.nii"), NIFTI_XFORM_SCANNER_ANAT, 0));
  nifti_image_free(makeNifti(path("b.nii.gz"), NIFTI_XFORM_SCANNER_ANAT, 0));
  const auto report = volume::convertToVdb({{"a", path("a.nii")}, {"b", path("b.nii.gz")}},
                                           path("ab.vdb"), ConvertOptions{});
  ASSERT_EQ(report.size(), 2u);
  openvdb::io::File f(path("ab.vdb"));
  f.open();
  auto grids = f.getGrids();
  ASSERT_EQ(grids->size(), 2u);
  EXPECT_EQ((*grids)[0]->getName(), "a");
  EXPECT_EQ((*grids)[1]->getName(), "b");
}

TEST_F(Convert, MissingInputIsIoErrorNamingTheFile) {
  try {
    volume::convertToVdb({{"x", path("nope.nii.gz")}}, path("x.vdb"), ConvertOptions{});
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.nii.gz"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path("x.vdb")));
}

TEST_F(Convert, RawSizeMismatchIsIoErrorAndKeepsOldOutput) {
  std::ofstream(path("out.vdb")) << "old";
  const std::string in = writeRaw("short.raw", pattern(59), false);
  try {
    volume::convertToVdb({{"ct", in}}, path("out.vdb"),
                         rawOptions(IVec3(5, 4, 3), RawVoxelType::Int16, false, DVec3(1.0)));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("short.raw"), std::string::npos) << msg;
    EXPECT_NE(msg.find("118 bytes"), std::string::npos) << msg;
    EXPECT_NE(msg.find("expected"), std::string::npos) << msg;
    EXPECT_NE(msg.find("120"), std::string::npos) << msg;
  }
  std::ifstream old(path("out.vdb"));
  std::string text((std::istreambuf_iterator<char>(old)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "old");
}

TEST_F(Convert, BadDimsAndMismatchedInputsAreSceneErrors) {
  const std::string a = writeRaw("a.raw", pattern(60), false);
  EXPECT_THROW(volume::convertToVdb({{"a", a}}, path("o.vdb"),
                                    rawOptions(IVec3(5, 0, 12), RawVoxelType::Int16, false, DVec3(1.0))),
               SceneError);
  nifti_image_free(makeNifti(path("n.nii"), NIFTI_XFORM_SCANNER_ANAT, 0));
  // Different grids in one output: a 5x4x3 raw next to a 4x3x2 NIfTI.
  try {
    volume::convertToVdb({{"n", path("n.nii")}, {"a", a}}, path("o.vdb"),
                         rawOptions(IVec3(5, 4, 3), RawVoxelType::Int16, false, DVec3(1.0)));
    FAIL() << "expected SceneError";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("a.raw"), std::string::npos) << msg;
    EXPECT_NE(msg.find("n.nii"), std::string::npos) << msg;
    EXPECT_NE(msg.find("does not match"), std::string::npos) << msg;
  }
  // A name given twice; equal dims but another transform; a raw input without a layout.
  const std::string b = writeRaw("b.raw", pattern(60), false);
  ConvertOptions o = rawOptions(IVec3(5, 4, 3), RawVoxelType::Int16, false, DVec3(1.0));
  nifti_image_free(makeNifti(path("n2.nii"), 0, 0));  // pixdim 1.5 x 2 x 3, dims 4x3x2
  EXPECT_THROW(volume::convertToVdb({{"a", a}, {"a", b}}, path("o.vdb"), o), SceneError);  // name twice
  EXPECT_THROW(volume::convertToVdb({{"n", path("n.nii")}, {"n2", path("n2.nii")}}, path("o.vdb"), o),
               SceneError);
  EXPECT_THROW(volume::convertToVdb({{"a", a}}, path("o.vdb"), ConvertOptions{}), SceneError);  // raw w/o layout
  EXPECT_FALSE(fs::exists(path("o.vdb")));
}

TEST_F(Convert, NotANiftiOrTruncatedFileIsIoError) {
  std::ofstream(path("junk.nii")) << "this is not a NIfTI header";
  EXPECT_THROW(volume::convertToVdb({{"j", path("junk.nii")}}, path("j.vdb"), ConvertOptions{}),
               IoError);
  // A valid header whose voxel data is cut short.
  nifti_image_free(makeNifti(path("cut.nii"), NIFTI_XFORM_SCANNER_ANAT, 0));
  fs::resize_file(path("cut.nii"), fs::file_size(path("cut.nii")) - 10);
  try {
    volume::convertToVdb({{"c", path("cut.nii")}}, path("c.vdb"), ConvertOptions{});
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path("c.vdb")));
}

TEST_F(Convert, RawVoxelTypeNames) {
  EXPECT_EQ(volume::parseRawVoxelType("uint16"), RawVoxelType::UInt16);
  EXPECT_EQ(volume::parseRawVoxelType("double"), RawVoxelType::Float64);
  EXPECT_EQ(volume::rawVoxelBytes(RawVoxelType::Float64), 8);
  EXPECT_STREQ(volume::rawVoxelTypeName(RawVoxelType::Int8), "int8");
  EXPECT_THROW(volume::parseRawVoxelType("int12"), SceneError);
  EXPECT_TRUE(volume::isNiftiPath("a/B.NII.GZ"));
  EXPECT_FALSE(volume::isNiftiPath("a.raw"));
}

TEST_F(Convert, SharedItkHeadHasItsSpacing) {
  const fs::path file =
      fs::path(MFRT_SHARED_DATA_DIR) / "nifti" / "KmeansTest_T1UCharRaw.nii.gz";
  if (!fs::exists(file))
    GTEST_SKIP() << "sample data not present: " << file
                 << " (the ../shared/data folder is only on machines that have it)";
  const auto report = volume::convertToVdb({{"t1", file.string()}}, path("itk.vdb"), ConvertOptions{});
  ASSERT_EQ(report.size(), 1u);
  EXPECT_EQ(report[0].dims, IVec3(128, 128, 62));
  EXPECT_NEAR(report[0].spacing.x, 2.0, 1e-6);
  EXPECT_NEAR(report[0].spacing.y, 2.0, 1e-6);
  EXPECT_NEAR(report[0].spacing.z, 3.0, 1e-6);
  EXPECT_EQ(report[0].valueType, "int32");
  EXPECT_GT(report[0].activeVoxels, 0u);
  EXPECT_LT(report[0].activeVoxels, 128u * 128u * 62u);
  auto grid = readGrid(path("itk.vdb"), "t1");
  EXPECT_TRUE(grid->voxelSize().eq(openvdb::Vec3d(2.0, 2.0, 3.0), 1e-6));
}

}  // namespace
