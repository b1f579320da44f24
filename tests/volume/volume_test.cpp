// Multi-field volumes: every supported grid type loads as a field with the right values,
// duplicate grid names are addressed by index (never merged), vec3 grids give components
// and magnitude, masks apply to integer grids only, and fields must share a transform.
#include "volume/volume.h"
#include "volume/volume_impl.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "core/errors.h"
#include "tests/volume/grid_files.h"

namespace mfrt::volume {
namespace {
namespace fs = std::filesystem;

std::string tempFile(const std::string& name) {
  return (fs::temp_directory_path() /
          ("mfrt-volume-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

FieldDesc fileField(const std::string& name, const std::string& file, const std::string& grid) {
  FieldDesc d;
  d.name = name;
  d.file = file;
  d.grid = grid;
  return d;
}

template <class E>
std::string errorOf(VolumeBuilder& b, const FieldDesc& d) {
  try {
    b.add(d);
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for field " << d.name;
  return {};
}

class VolumeFile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_path = tempFile("multi.vdb");
    testing::writeMultiGridVdb(s_path);
  }
  static void TearDownTestSuite() { fs::remove(s_path); }
  static std::string s_path;
};
std::string VolumeFile::s_path;

TEST_F(VolumeFile, LoadsEveryGridTypeAsAField) {
  VolumeBuilder b;
  b.add(fileField("density", s_path, "density"));
  b.add(fileField("temperature", s_path, "temperature"));
  b.add(fileField("labels", s_path, "labels"));
  b.add(fileField("packed", s_path, "packed"));
  b.add(fileField("flag", s_path, "flag"));
  FieldDesc mag = fileField("speed", s_path, "velocity");
  mag.component = FieldComponent::Magnitude;
  b.add(mag);
  FieldDesc y = fileField("vy", s_path, "velocity");
  y.component = FieldComponent::Y;
  b.add(y);
  const auto v = b.build();
  ASSERT_EQ(v->fieldCount(), 7u);
  EXPECT_EQ(v->field(0).valueType, "float");
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, 2.0);
  EXPECT_EQ(v->field(1).valueType, "double");
  EXPECT_DOUBLE_EQ(v->field(1).minValue, 0.25);
  EXPECT_EQ(v->field(2).valueType, "int32");
  EXPECT_TRUE(v->field(2).integer);
  EXPECT_DOUBLE_EQ(v->field(2).minValue, 1.0);
  EXPECT_DOUBLE_EQ(v->field(2).maxValue, 4.0);
  EXPECT_EQ(v->field(2).activeVoxels, 64u);
  EXPECT_DOUBLE_EQ(v->field(3).maxValue, double(0xABCD));
  EXPECT_DOUBLE_EQ(v->field(4).maxValue, 1.0);
  EXPECT_EQ(v->field(4).activeVoxels, 64u);
  EXPECT_DOUBLE_EQ(v->field(5).maxValue, 5.0);
  EXPECT_DOUBLE_EQ(v->field(6).minValue, -4.0);
  EXPECT_DOUBLE_EQ(v->voxelSize(), 0.5);
  // Active (0..3)^3 widened by one voxel, at 0.5 world units per voxel.
  EXPECT_DOUBLE_EQ(v->worldBounds().lower.x, -0.5);
  EXPECT_DOUBLE_EQ(v->worldBounds().upper.z, 2.0);
  EXPECT_EQ(v->findField("labels"), std::optional<std::size_t>(2));
  EXPECT_FALSE(v->findField("nope"));
  EXPECT_EQ(VolumeBuilder::gridNames(s_path).size(), 8u);
}

TEST_F(VolumeFile, DuplicateNamesAreAddressedByIndexNotMerged) {
  const std::vector<std::string> names = VolumeBuilder::gridNames(s_path);
  ASSERT_EQ(names.size(), 8u);
  EXPECT_EQ(names[6], "dup");
  EXPECT_EQ(names[7], "dup");
  VolumeBuilder b;
  const std::string what = errorOf<SceneError>(b, fileField("d", s_path, "dup"));
  EXPECT_NE(what.find("2 grids are named 'dup'"), std::string::npos) << what;
  EXPECT_NE(what.find("indices 6, 7"), std::string::npos) << what;
  EXPECT_NE(what.find("gridIndex"), std::string::npos) << what;
  FieldDesc first = fileField("first", s_path, "");
  first.gridIndex = 6;
  FieldDesc second = fileField("second", s_path, "dup");  // name + index: checked
  second.gridIndex = 7;
  b.add(first);
  b.add(second);
  const auto v = b.build();
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, 1.0);
  EXPECT_DOUBLE_EQ(v->field(1).maxValue, 3.0);
  EXPECT_NE(v->field(1).source.find("#7"), std::string::npos);
  FieldDesc wrong = fileField("w", s_path, "density");
  wrong.gridIndex = 7;
  EXPECT_NE(errorOf<SceneError>(b, wrong).find("grid 7 is named 'dup', not 'density'"), std::string::npos);
  FieldDesc out = fileField("o", s_path, "");
  out.gridIndex = 8;
  EXPECT_NE(errorOf<SceneError>(b, out).find("no grid at index 8"), std::string::npos);
}

TEST_F(VolumeFile, OverlappingMasksCutSubFieldsOutOfOneIntegerGrid) {
  VolumeBuilder b;
  FieldDesc hi = fileField("hi", s_path, "packed");
  hi.mask = makeMaskedField(0xFF00, 8);
  FieldDesc mid = fileField("mid", s_path, "packed");
  mid.mask = makeMaskedField(0x0FF0, 4);  // overlaps both neighbours
  FieldDesc lo = fileField("lo", s_path, "packed");
  lo.mask = makeMaskedField(0x00FF, 0);
  b.add(hi);
  b.add(mid);
  b.add(lo);
  const auto v = b.build();
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, double(0xAB));
  EXPECT_DOUBLE_EQ(v->field(1).maxValue, double(0xBC));
  EXPECT_DOUBLE_EQ(v->field(2).minValue, double(0xCD));
}

TEST_F(VolumeFile, InvalidFieldsAreRejectedAtLoad) {
  VolumeBuilder b;
  FieldDesc masked = fileField("m", s_path, "density");
  masked.mask = MaskedField{0xFF, 0};
  EXPECT_NE(errorOf<SceneError>(b, masked).find("'mask' needs an integer grid"), std::string::npos);
  EXPECT_NE(errorOf<SceneError>(b, fileField("v", s_path, "velocity")).find("needs 'component'"),
            std::string::npos);
  FieldDesc comp = fileField("c", s_path, "density");
  comp.component = FieldComponent::X;
  EXPECT_NE(errorOf<SceneError>(b, comp).find("needs a vec3 grid"), std::string::npos);
  const std::string missing = errorOf<SceneError>(b, fileField("x", s_path, "densty"));
  EXPECT_NE(missing.find("no grid named 'densty'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("'temperature' (double)"), std::string::npos) << missing;
  EXPECT_NE(errorOf<IoError>(b, fileField("x", s_path + ".missing", "a")).find("not found"), std::string::npos);
  b.add(fileField("density", s_path, "density"));
  EXPECT_NE(errorOf<SceneError>(b, fileField("density", s_path, "temperature")).find("two fields are named"),
            std::string::npos);
}

TEST(Volume, FieldsOnDifferentLatticesKeepTheirOwnTransforms) {
  // Issue 18: "b" (voxel size 2) beside "a" (voxel size 1) was refused; now each keeps its
  // own transform, the first field's is the reference, and the extent is the union of each
  // field's active box widened by one of its own voxels: a [-1, 2], b [-2, 4].
  const std::string path = tempFile("mismatch.vdb");
  testing::writeMismatchedVdb(path);
  VolumeBuilder b;
  b.add(fileField("fa", path, "a"));
  b.add(fileField("fb", path, "b"));
  const std::shared_ptr<const Volume> v = b.build();
  EXPECT_TRUE(v->impl().fields[0].onReferenceLattice);
  EXPECT_FALSE(v->impl().fields[1].onReferenceLattice);
  EXPECT_FALSE(v->impl().oneLattice());
  EXPECT_EQ(v->voxelSize(), 1.0);  // the reference lattice's
  EXPECT_EQ(v->worldBounds().lower, DVec3(-2.0));
  EXPECT_EQ(v->worldBounds().upper, DVec3(4.0));
  fs::remove(path);
}

TEST(Volume, ProceduralLabelAndPackedFieldsAreIntegerGrids) {
  VolumeBuilder b;
  FieldDesc labels;
  labels.name = "labels";
  labels.label = true;
  ProceduralDesc s;
  s.kind = ProceduralDesc::Kind::Spheres;
  s.voxelSize = 0.1;
  s.spheres = {{DVec3(0.0), 0.5, 3}, {DVec3(0.2, 0, 0), 0.2, 7}};
  labels.procedural = s;
  b.add(labels);
  FieldDesc packed;
  packed.name = "red";
  ProceduralDesc p;
  p.kind = ProceduralDesc::Kind::Pack;
  p.voxelSize = 0.1;
  auto box = std::make_shared<ProceduralDesc>();
  box->kind = ProceduralDesc::Kind::Box;
  box->voxelSize = 0.1;
  box->value = 0.5;
  p.parts = {PackPart{box, 8, 8, 0.0, 1.0}};
  packed.procedural = p;
  packed.mask = makeMaskedField(0xFF00, 8);
  b.add(packed);
  const auto v = b.build();
  EXPECT_TRUE(v->field(0).integer);
  EXPECT_EQ(v->field(0).interpolation, Interpolation::Nearest);  // label default
  EXPECT_DOUBLE_EQ(v->field(0).minValue, 3.0);
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, 7.0);
  EXPECT_EQ(v->field(1).interpolation, Interpolation::Trilinear);
  EXPECT_DOUBLE_EQ(v->field(1).maxValue, 128.0);  // round(0.5 * 255)
}

}  // namespace
}  // namespace mfrt::volume
