// Scene-file errors: each kind of bad input gives one clear SceneError/IoError naming the
// file, the JSON location and what was expected; good files load with their defaults.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "scenes/scene_loader.h"
#include "tests/scenes/test_vdb.h"
#include "volume/volume.h"

namespace mfrt::scenes {
namespace {
namespace fs = std::filesystem;

class SceneLoader : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("mfrt-loader-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = m_dir / name;
    std::ofstream(p) << text;
    return p.string();
  }

  /// Expects loading `text` to throw E whose message contains every fragment.
  template <class E>
  void expectError(const std::string& text, std::initializer_list<std::string> fragments) {
    const std::string path = write("scene.json", text);
    try {
      loadScene(path);
      FAIL() << "no error for:\n" << text;
    } catch (const E& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("scene.json"), std::string::npos) << what;
      for (const std::string& f : fragments) EXPECT_NE(what.find(f), std::string::npos) << what;
    }
  }

  fs::path m_dir;
};

const char* kCamera = R"("camera": {"position": [0, 0, 5], "resolution": [8, 6]})";
const char* kTransfer =
    R"("transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]]})";

std::string procedural() {
  return std::string(R"("volume": {"procedural": {"type": "box", "voxelSize": 0.25}, )") +
         kTransfer + "}";
}

TEST_F(SceneLoader, LoadsMinimalSceneWithCommentsAndDefaults) {
  const std::string path = write("scene.json", std::string("// a comment\n{") + kCamera + ",\n/* block */ " +
                                                   procedural() + "}");
  const Scene scene = loadScene(path);
  EXPECT_EQ(scene.camera.width(), 8);
  EXPECT_EQ(scene.camera.height(), 6);
  ASSERT_TRUE(scene.volume.has_value());
  EXPECT_DOUBLE_EQ(scene.integrator.stepVoxels, 0.5);
  EXPECT_DOUBLE_EQ(scene.worldOpacityUnit(), 0.25);  // default: one voxel
  EXPECT_DOUBLE_EQ(scene.worldStep(), 0.125);
  // Relative output path resolves from the scene's folder.
  EXPECT_EQ(fs::path(scene.output.path).parent_path(), m_dir);
}

TEST_F(SceneLoader, QuadratureChoice) {
  EXPECT_FALSE(loadScene(write("a.json", std::string("{") + kCamera + ", " + procedural() + "}"))
                   .integrator.riemann);
  EXPECT_TRUE(loadScene(write("b.json", std::string("{") + kCamera + ", " + procedural() +
                                            ", \"integrator\": {\"quadrature\": \"riemann\"}}"))
                  .integrator.riemann);
  expectError<SceneError>(std::string("{") + kCamera + ", " + procedural() + ", \"integrator\": {\"quadrature\": \"simpson\"}}",
                          {"/integrator/quadrature"});
}

TEST_F(SceneLoader, MissingFile) {
  EXPECT_THROW(loadScene((m_dir / "nope.json").string()), IoError);
}

TEST_F(SceneLoader, MalformedJsonNamesLineAndColumn) {
  expectError<SceneError>("{\n  \"camera\": {\n    \"position\": [0, 0, 5],,\n  }\n}", {":3:", "malformed JSON"});
}

TEST_F(SceneLoader, MissingKey) {
  expectError<SceneError>(std::string("{\"camera\": {\"resolution\": [8, 6]}, ") + procedural() + "}",
                          {"/camera/position", "missing"});
}

TEST_F(SceneLoader, WrongType) {
  expectError<SceneError>(std::string("{\"camera\": {\"position\": \"far\"}, ") + procedural() + "}",
                          {"/camera/position", "expected an array of 3 numbers", "string"});
  expectError<SceneError>(std::string("{") + kCamera + ", " + procedural() + ", \"integrator\": {\"step\": -1}}",
                          {"/integrator/step", "> 0"});
}

TEST_F(SceneLoader, UnknownKeyIsAnError) {
  expectError<SceneError>(std::string("{") + kCamera + ", " + procedural() + ", \"integrator\": {\"stepp\": 1}}",
                          {"/integrator/stepp", "unknown key"});
  expectError<SceneError>(std::string("{") + kCamera + ", " + procedural() + ", \"backgroud\": [0, 0, 0]}",
                          {"/backgroud", "unknown key"});
}

TEST_F(SceneLoader, MissingVdbFile) {
  expectError<IoError>(std::string("{") + kCamera + R"(, "volume": {"file": "missing.vdb", )" + kTransfer + "}}",
                       {"/volume/file", "missing.vdb", "not found"});
  // With a grid named, the message is still at /volume/file (not /volume/grid), with the
  // absolute path the relative one resolved to.
  const std::string resolved = fs::absolute(m_dir / "sub" / "missing.vdb").lexically_normal().string();
  expectError<IoError>(std::string("{") + kCamera +
                           R"(, "volume": {"file": "sub/missing.vdb", "grid": "density", )" + kTransfer + "}}",
                       {"/volume/file: volume file not found: " + resolved, "'sub/missing.vdb' from the scene"});
  // The multi-field form's shared 'file' is named at the volume, not at a field.
  expectError<IoError>(std::string("{") + kCamera + R"(, "volume": {"file": "missing.vdb", "fields": [{"name": "a", "grid": "x"}],
                          "decoder": {"L0": {"field": "a", "table": {"labels": [[1, 1, 1, 1, 1]]}}}}})",
                       {"/volume/file: volume file not found"});
}

TEST_F(SceneLoader, GridNameNotInFileListsTheGrids) {
  testing::writeTestVdb((m_dir / "two.vdb").string());
  expectError<SceneError>(std::string("{") + kCamera +
                              R"(, "volume": {"file": "two.vdb", "grid": "densty", )" + kTransfer + "}}",
                          {"/volume/grid", "densty", "'density'", "'temperature'"});
  // The right name loads.
  const Scene scene = loadScene(write("ok.json", std::string("{") + kCamera +
                                                     R"(, "volume": {"file": "two.vdb", "grid": "temperature", )" +
                                                     kTransfer + "}}"));
  EXPECT_DOUBLE_EQ(scene.volume->fields->field(0).maxValue, 0.5);
}

TEST_F(SceneLoader, CorruptVdbFile) {
  write("bad.vdb", "this is not an OpenVDB file");
  expectError<IoError>(std::string("{") + kCamera + R"(, "volume": {"file": "bad.vdb", )" + kTransfer + "}}",
                       {"bad.vdb", "/volume/file"});
}

TEST_F(SceneLoader, MissingMeshFile) {
  expectError<IoError>(std::string("{") + kCamera + R"(, "meshes": [{"file": "bunny.obj"}]})",
                       {"/meshes/0/file", "bunny.obj", "not found"});
}

TEST_F(SceneLoader, MeshWithBadIndexIsAnError) {
  write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  const std::string path = write("scene.json", std::string("{") + kCamera + R"(, "meshes": [{"file": "bad.obj"}]})");
  EXPECT_THROW(loadScene(path), Error);
}

TEST_F(SceneLoader, LoadsObjAndPlyMeshes) {
  write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write("tri.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const Scene scene = loadScene(write(
      "scene.json", std::string("{") + kCamera +
                        R"(, "meshes": [{"file": "tri.obj", "transform": {"translate": [0, 0, 2]}}, {"file": "tri.ply"}]})"));
  ASSERT_EQ(scene.meshes.size(), 2u);
  EXPECT_EQ(scene.meshes[0].mesh.triangleCount(), 1u);
  EXPECT_EQ(scene.meshes[1].mesh.triangleCount(), 1u);
  EXPECT_FLOAT_EQ(scene.meshes[0].mesh.positions[0].z, 2.0f);
}

TEST_F(SceneLoader, BadResolutionAndColour) {
  expectError<SceneError>(std::string(R"({"camera": {"position": [0, 0, 5], "resolution": [0, 6]}, )") + procedural() + "}",
                          {"/camera/resolution/0"});
  expectError<SceneError>(std::string("{") + kCamera + ", " + procedural() + R"(, "background": [0, 2, 0]})",
                          {"/background/1", "[0, 1]"});
}

TEST_F(SceneLoader, EmptySceneIsAnError) {
  expectError<SceneError>(std::string("{") + kCamera + "}", {"neither a volume nor meshes"});
}

}  // namespace
}  // namespace mfrt::scenes
