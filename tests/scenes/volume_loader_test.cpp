// The "volume" object of the scene format: the multi-field form (fields from files by name
// or index, procedural fields, masks, components, decoder slots, operators, classification)
// loads into the right Volume and VolumeClassifier, the single-field shorthand still works,
// and every bad key gives a SceneError naming the file and the JSON pointer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "scenes/scene_loader.h"
#include "tests/volume/grid_files.h"
#include "volume/volume.h"
#include "volume/volume_classifier.h"

namespace mfrt::scenes {
namespace {
namespace fs = std::filesystem;

class VolumeLoader : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("mfrt-volume-loader-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(m_dir);
    testing::writeMultiGridVdb((m_dir / "multi.vdb").string());
  }
  void TearDown() override { fs::remove_all(m_dir); }

  Scene load(const std::string& volume) {
    const fs::path p = m_dir / "scene.json";
    std::ofstream(p) << R"({"camera": {"position": [0, 0, 5], "resolution": [8, 6]}, "volume": )" << volume << "}";
    return loadScene(p.string());
  }
  template <class E = SceneError>
  void expectError(const std::string& volume, std::initializer_list<std::string> fragments) {
    try {
      load(volume);
      FAIL() << "no error for:\n" << volume;
    } catch (const E& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("scene.json"), std::string::npos) << what;
      for (const std::string& f : fragments) EXPECT_NE(what.find(f), std::string::npos) << what;
    }
  }
  fs::path m_dir;
};

const char* kTable = R"({"range": [0, 4], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [4, 1]]})";

std::string twoFields(const std::string& extraField = "", const std::string& extraDecoder = "",
                      const std::string& extraVolume = "") {
  return std::string(R"({"file": "multi.vdb", "fields": [
      {"name": "i", "grid": "density"},
      {"name": "s", "grid": "labels", "label": true})") + extraField + R"(],
    "decoder": {"L0": {"field": "i", "table": )" + kTable + R"(},
                "L1": {"field": "s", "table": {"labels": [[1, 1, 0, 0, 1]], "default": [0, 0, 0, 0]}})" +
         extraDecoder + "}" + extraVolume + "}";
}

TEST_F(VolumeLoader, LoadsTheMultiFieldForm) {
  const Scene s = load(R"({"file": "multi.vdb", "fields": [
      {"name": "i", "grid": "density"},
      {"name": "s", "grid": "labels", "label": true},
      {"name": "hi", "grid": "packed", "mask": "0xff00", "shift": 8},
      {"name": "d1", "gridIndex": 7, "interpolation": "nearest"},
      {"name": "speed", "grid": "velocity", "component": "magnitude"},
      {"name": "p", "procedural": {"type": "box", "voxelSize": 0.5, "lower": [0, 0, 0], "upper": [1, 1, 1]}}],
    "decoder": {"L0": {"field": "i", "table": {"range": [0, 4], "rgba": [[0, 0, 0, 0, 0], [4, 1, 1, 1, 1]]}},
                "L1": {"field": "s", "table": {"labels": [[1, 1, 0, 0, 1], [3, 0, 1, 0, 1]], "bits": 4}},
                "L2": {"field": "hi", "table": {"entries": [[0, 0, 0, 0], [1, 1, 1, 1]], "range": [0, 255]}},
                "L3": {"field": "d1", "table": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]]}},
                "op10": ["and", "and", "and", "or"],
                "op32": {"ops": "max", "bits": 8},
                "opTop": "complement_multiply"},
    "classification": "mixed"})");
  ASSERT_TRUE(s.volume);
  const volume::Volume& v = *s.volume->fields;
  ASSERT_EQ(v.fieldCount(), 6u);
  EXPECT_DOUBLE_EQ(v.field(2).maxValue, double(0xAB));
  EXPECT_DOUBLE_EQ(v.field(3).maxValue, 3.0);
  EXPECT_EQ(v.field(3).interpolation, volume::Interpolation::Nearest);
  EXPECT_EQ(v.field(1).interpolation, volume::Interpolation::Nearest);  // label default
  EXPECT_DOUBLE_EQ(v.field(4).maxValue, 5.0);
  const volume::VolumeClassifier& c = *s.volume->classifier;
  EXPECT_EQ(c.order(), volume::ClassificationOrder::Mixed);
  EXPECT_EQ(c.slotField(0), 0);
  EXPECT_EQ(c.slotField(3), 3);
  EXPECT_EQ(c.labelSlots(), 0b10u);
  EXPECT_EQ(c.decoder().op10().op(0), volume::ChannelOp::And);
  EXPECT_EQ(c.decoder().op10().op(3), volume::ChannelOp::Or);
  EXPECT_EQ(c.decoder().op32().bitWidth(), 8);
  EXPECT_EQ(c.decoder().opTop().op(2), volume::ChannelOp::ComplementMultiply);
  EXPECT_EQ(c.decoder().table(1).bitWidth(), 4);
  EXPECT_EQ(c.decoder().fieldCount(), 4);
}

TEST_F(VolumeLoader, ShorthandIsAOneFieldDecoder) {
  const Scene s = load(std::string(R"({"file": "multi.vdb", "grid": "temperature", "transferFunction": )") + kTable + "}");
  EXPECT_EQ(s.volume->fields->fieldCount(), 1u);
  EXPECT_EQ(s.volume->classifier->order(), volume::ClassificationOrder::InterpolateThenClassify);
  const Scene d = load(twoFields());
  EXPECT_EQ(d.volume->classifier->order(), volume::ClassificationOrder::ClassifyThenInterpolate);
}

TEST_F(VolumeLoader, ErrorsNameThePointer) {
  expectError(twoFields(R"(, {"name": "x", "grid": "density", "colour": 1})"), {"/volume/fields/2/colour", "unknown key"});
  expectError(twoFields(R"(, {"name": "x", "grid": "dup"})"), {"/volume/fields/2", "2 grids are named 'dup'", "gridIndex"});
  expectError(twoFields(R"(, {"name": "x", "gridIndex": 99})"), {"/volume/fields/2", "no grid at index 99"});
  expectError(twoFields(R"(, {"name": "x", "grid": "density", "mask": 255})"), {"/volume/fields/2", "needs an integer grid"});
  expectError(twoFields(R"(, {"name": "x", "grid": "packed", "mask": "0xzz"})"), {"/volume/fields/2/mask", "non-zero integer mask"});
  expectError(twoFields(R"(, {"name": "x", "grid": "packed", "shift": 2})"), {"/volume/fields/2/shift", "needs a 'mask'"});
  expectError(twoFields(R"(, {"name": "x", "grid": "packed", "mask": 255, "shift": 8})"), {"/volume/fields/2/mask", "discards every bit"});
  expectError(twoFields(R"(, {"name": "x", "grid": "velocity", "component": "w"})"), {"/volume/fields/2/component", "'magnitude'"});
  expectError(twoFields(R"(, {"name": "x", "grid": "velocity"})"), {"/volume/fields/2", "needs 'component'"});
  expectError(twoFields(R"(, {"name": "x", "grid": "density", "interpolation": "cubic"})"), {"/volume/fields/2/interpolation", "'nearest'"});
  expectError(twoFields(R"(, {"name": "i", "grid": "temperature"})"), {"/volume/fields/2", "two fields are named 'i'"});
  expectError(twoFields(R"(, {"name": "x"})"), {"/volume/fields/2", "'grid'", "'gridIndex'"});
  expectError(twoFields("", R"(, "L2": {"field": "nope", "table": {"labels": [[1, 1, 1, 1, 1]]}})"),
              {"/volume/decoder/L2/field", "no field named 'nope'", "'i', 's'"});
  expectError(twoFields("", R"(, "L4": {})"), {"/volume/decoder/L4", "unknown key"});
  expectError(twoFields("", R"(, "op10": ["and", "and", "or"])"), {"/volume/decoder/op10", "array of 4"});
  expectError(twoFields("", R"(, "op10": ["and", "and", "nand", "maximum"])"), {"/volume/decoder/op10/3", "complement_multiply"});
  expectError(twoFields("", R"(, "op32": {"ops": "or", "bits": 17})"), {"/volume/decoder/op32/bits", "[1, 16]"});
  expectError(twoFields("", "", R"(, "classification": "classifyFirst")"), {"/volume/classification", "'mixed'"});
  expectError(twoFields("", "", R"(, "transferFunction": {})"), {"/volume/transferFunction", "single-field form"});
  expectError(R"({"file": "multi.vdb", "fields": [{"name": "i", "grid": "density"}], "decoder": {}})",
              {"/volume/decoder", "at least one slot"});
  expectError(R"({"file": "multi.vdb", "fields": [{"name": "i", "grid": "density"}],
                  "decoder": {"L0": {"field": "i", "table": {"labels": [[1, 2, 0, 0, 1]]}}}})",
              {"/volume/decoder/L0/table/labels/0/1", "[0, 1]"});
  expectError(R"({"file": "multi.vdb", "fields": [{"name": "i", "grid": "density"}],
                  "decoder": {"L0": {"field": "i", "table": {"range": [0, 1]}}}})",
              {"/volume/decoder/L0/table", "expected a table"});
  expectError(R"({"file": "multi.vdb", "fields": [{"name": "i", "grid": "density"}],
                  "decoder": {"L0": {"field": "i", "table": {"rgba": [[1, 0, 0, 0, 0], [0, 1, 1, 1, 1]]}}}})",
              {"/volume/decoder/L0/table", "sorted"});
  expectError(R"({"fields": [{"name": "i", "procedural": {"type": "spheres", "spheres": [{"center": [0, 0, 0], "radius": 1, "label": 0}]}}],
                  "decoder": {"L0": {"field": "i", "table": {"labels": [[1, 1, 1, 1, 1]]}}}})",
              {"/volume/fields/0/procedural/spheres/0/label", "[1, 2^31]"});
  // Fields on different lattices load (issue 18), but a slot classified per voxel
  // (classifyThenInterpolate, the multi-field default) cannot read one off the reference.
  expectError<UnsupportedError>(R"({"fields": [{"name": "a", "procedural": {"type": "box", "voxelSize": 0.5}},
                             {"name": "b", "procedural": {"type": "box", "voxelSize": 0.25}}],
                  "decoder": {"L0": {"field": "b", "table": {"labels": [[1, 1, 1, 1, 1]]}}}})",
              {"/volume/decoder", "field 'b' (voxel size [0.25, 0.25, 0.25])", "field 'a' (voxel size [0.5, 0.5, 0.5]",
               "interpolateThenClassify"});
  load(R"({"fields": [{"name": "a", "procedural": {"type": "box", "voxelSize": 0.5}},
                      {"name": "b", "procedural": {"type": "box", "voxelSize": 0.25}}],
           "classification": "interpolateThenClassify",
           "decoder": {"L0": {"field": "b", "table": {"labels": [[1, 1, 1, 1, 1]]}}}})");
  expectError<IoError>(R"({"fields": [{"name": "a", "file": "missing.vdb", "grid": "x"}],
                  "decoder": {"L0": {"field": "a", "table": {"labels": [[1, 1, 1, 1, 1]]}}}})",
                       {"/volume/fields/0", "not found"});
}

}  // namespace
}  // namespace mfrt::scenes
