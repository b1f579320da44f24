// Volumes from in-memory OpenVDB grids go through the file path's checks: value ranges,
// sharing of float grids, conversion of other types, shared transforms, bad sources.
#include <gtest/gtest.h>

#include "core/errors.h"
#include "volume/openvdb_interop.h"

namespace mfrt::volume {
namespace {

openvdb::FloatGrid::Ptr cubeGrid(float value, double voxel) {
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  auto acc = g->getAccessor();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) acc.setValue(openvdb::Coord(i, j, k), value * float(1 + i));
  return g;
}

TEST(OpenVdbInterop, FloatGridBecomesAField) {
  const auto grid = cubeGrid(0.25f, 0.1);
  const auto v = volumeFromGrids({{"density", grid}});
  ASSERT_EQ(v->fieldCount(), 1u);
  EXPECT_EQ(v->field(0).name, "density");
  EXPECT_EQ(v->field(0).valueType, "float");
  EXPECT_EQ(v->field(0).activeVoxels, 64u);
  EXPECT_DOUBLE_EQ(v->field(0).minValue, 0.25);
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, 1.0);
  EXPECT_NEAR(v->voxelSize(), 0.1, 1e-12);
  // Active voxels 0..3 widened by one voxel for the trilinear support: [-0.1, 0.4].
  EXPECT_NEAR(v->worldBounds().lower.x, -0.1, 1e-12);
  EXPECT_NEAR(v->worldBounds().upper.x, 0.4, 1e-12);
}

TEST(OpenVdbInterop, OtherValueTypesAreConverted) {
  openvdb::initialize();
  auto d = openvdb::DoubleGrid::create(0.0);
  d->tree().setValue(openvdb::Coord(1, 2, 3), 2.5);
  auto labels = openvdb::Int32Grid::create(0);
  labels->tree().setValue(openvdb::Coord(1, 2, 3), 7);
  VolumeBuilder b;
  FieldDesc desc;
  desc.name = "intensity";
  addGridField(b, d, desc);
  desc.name = "label";
  desc.label = true;
  addGridField(b, labels, desc);
  const auto v = b.build();
  ASSERT_EQ(v->fieldCount(), 2u);
  EXPECT_EQ(v->field(0).valueType, "double");
  EXPECT_DOUBLE_EQ(v->field(0).maxValue, 2.5);
  EXPECT_TRUE(v->field(1).integer);
  EXPECT_EQ(v->field(1).interpolation, Interpolation::Nearest);
  EXPECT_DOUBLE_EQ(v->field(1).maxValue, 7.0);
}

TEST(OpenVdbInterop, FieldsOnOtherLatticesAreKept) {
  // Issue 18: a grid at twice the voxel size was refused; it is now a field on its own
  // lattice (field_lattice.h), and the volume spans both fields' extents.
  VolumeBuilder b;
  FieldDesc desc;
  desc.name = "a";
  addGridField(b, cubeGrid(1.0f, 0.1), desc);
  desc.name = "b";
  EXPECT_EQ(addGridField(b, cubeGrid(1.0f, 0.2), desc), 1u);
  const std::shared_ptr<const Volume> v = b.build();
  EXPECT_EQ(v->fieldCount(), 2u);
  EXPECT_NEAR(v->voxelSize(), 0.1, 1e-12);  // the first field's lattice is the reference
}

TEST(OpenVdbInterop, BadSourcesAreSceneErrors) {
  VolumeBuilder b;
  FieldDesc desc;
  desc.name = "a";
  EXPECT_THROW(addGridField(b, nullptr, desc), SceneError);
  desc.file = "x.vdb";
  EXPECT_THROW(addGridField(b, cubeGrid(1.0f, 0.1), desc), SceneError);
  desc.file.clear();
  openvdb::initialize();
  EXPECT_THROW(addGridField(b, openvdb::Vec3IGrid::create(), desc), UnsupportedError);
  EXPECT_THROW(volumeFromGrids({}), SceneError);
}

}  // namespace
}  // namespace mfrt::volume
