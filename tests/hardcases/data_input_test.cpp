// Issue 9, "Data and input" (cases 17-22): hostile volumes, tables, meshes, scene files and
// output paths give one clear error (mfrt::Error naming the file, non-zero exit from the CLI),
// never a crash, a hang, a huge allocation or a half-written image. Where the scene loader
// tests (tests/scenes/scene_loader_test.cpp, tests/tools/cli_test.cpp) already cover a kind
// of wrong value it is not repeated. Index: tests/hardcases/README.md.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/film.h"
#include "core/image_writer.h"
#include "scenes/mesh_loader.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "tests/hardcases/hardcase_util.h"
#include "volume/lookup_table.h"
#include "volume/volume.h"

namespace mfrt {
namespace {

namespace fs = std::filesystem;
using hardcases::readFile;
using hardcases::tempDir;
using hardcases::writeFile;

const std::string kBinary = MFRT_BINARY;

/// Expects `f` to throw an mfrt::Error whose message contains `needle`.
template <class F>
void expectError(F f, const std::string& needle, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << what << ": no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << what << ": message '" << e.what() << "' lacks '" << needle << "'";
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not an mfrt::Error: " << e.what();
  }
}

std::string volumeScene(const std::string& file, const std::string& extra = "") {
  return R"({ "camera": { "position": [0, 0, 3], "resolution": [12, 12] },
    "volume": { "file": ")" + file + R"(", "grid": "density", "transferFunction": {
      "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]] } } )" + extra + "}";
}

openvdb::FloatGrid::Ptr blockGrid(float value = 1.0f) {
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setName("density");
  g->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
  auto acc = g->getAccessor();
  for (int i = -5; i < 5; ++i)
    for (int j = -5; j < 5; ++j)
      for (int k = -5; k < 5; ++k) acc.setValue(openvdb::Coord(i, j, k), value);
  return g;
}

// Case 17. NaN and +-Inf voxels (active and inactive) are the background: counted in
// FieldInfo::nonFiniteValues, the value range stays finite, the image is finite, and mfrt
// render warns with the count.
TEST(HardInput, Case17NonFiniteVoxelsAreBackgroundCountedAndReported) {
  openvdb::initialize();
  const std::string dir = tempDir("case17");
  auto g = blockGrid(0.5f);
  auto acc = g->getAccessor();
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  acc.setValue(openvdb::Coord(0, 0, 0), nan);
  acc.setValue(openvdb::Coord(1, 0, 0), inf);
  acc.setValue(openvdb::Coord(2, 0, 0), -inf);
  acc.setValueOnly(openvdb::Coord(7, 0, 0), nan);  // inactive but inside a leaf: sampled
  acc.setValueOff(openvdb::Coord(7, 0, 0), nan);
  openvdb::io::File(dir + "/nan.vdb").write({g});

  const scenes::Scene scene = scenes::parseScene(volumeScene("nan.vdb"), dir + "/scene.json");
  const volume::FieldInfo& f = scene.volume->fields->field(0);
  EXPECT_EQ(f.nonFiniteValues, 4u);
  EXPECT_EQ(f.activeVoxels, 1000u - 3u);
  EXPECT_EQ(f.minValue, 0.5);
  EXPECT_EQ(f.maxValue, 0.5);
  const scenes::RenderResult r = scenes::Renderer(scene).render(hardcases::oneThread());
  for (const Vec4& p : r.film.rgbaBuffer())
    ASSERT_TRUE(std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b) && std::isfinite(p.a));
  for (float t : r.film.transparencyBuffer()) ASSERT_TRUE(t >= 0.0f && t <= 1.0f);
  EXPECT_LT(r.film.transparency(6, 6), 0.9f);

  writeFile(dir + "/scene.json", volumeScene("nan.vdb"));
  std::string out;
  const int code = hardcases::run(kBinary + " render -q " + dir + "/scene.json -o " + dir +
                                      "/out.exr --threads 1 --stats " + dir + "/stats.json", out);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("4 NaN/Inf voxel values treated as background"), std::string::npos) << out;
  EXPECT_NE(readFile(dir + "/stats.json").find("\"nonFiniteVoxelValues\": 4"), std::string::npos);
}

// Case 18. Tables with opacity (or colour) outside [0, 1] are rejected with the JSON pointer;
// the table API rejects them too (channel operators saturate: ChannelOperator tests).
TEST(HardInput, Case18LookupTablesOutsideUnitRangeAreRejected) {
  for (const std::string bad : {R"([[0, 0], [1, 1.5]])", R"([[0, -0.1], [1, 0.5]])",
                                 R"([[0, 0], [1, 1e400]])"}) {
    const std::string text = R"({ "camera": { "position": [0, 0, 3] },
      "volume": { "procedural": { "type": "box" }, "transferFunction": {
        "color": [[0, 1, 1, 1]], "opacity": )" + bad + "} } }";
    expectError([&] { scenes::parseScene(text, "lut.json"); }, "lut.json", bad);
  }
  expectError([&] {
    scenes::parseScene(R"({ "camera": { "position": [0, 0, 3] }, "volume": { "procedural":
      { "type": "box" }, "transferFunction": { "color": [[0, 2, 1, 1]], "opacity": [[0, 1]] } } })",
                       "lut.json");
  }, "/volume/transferFunction/color/0", "colour 2");
  EXPECT_ANY_THROW(volume::LookupTable::fromEntries(0.0, 1.0, {Vec4(0.0f), Vec4(0, 0, 0, 1.5f)}));
  EXPECT_ANY_THROW(volume::LookupTable::fromEntries(0.0, 1.0, {Vec4(0.0f), Vec4(0, 0, 0, -0.5f)}));
}

// Case 19. Truncated, wrong-magic and corrupt .vdb files; absurd bounding boxes and voxel
// sizes: an mfrt::Error naming the file, exit code 1 from the CLI.
TEST(HardInput, Case19BrokenVdbFilesGiveAClearError) {
  openvdb::initialize();
  const std::string dir = tempDir("case19");
  openvdb::io::File(dir + "/good.vdb").write({blockGrid()});
  const std::string good = readFile(dir + "/good.vdb");
  ASSERT_GT(good.size(), 200u);
  writeFile(dir + "/truncated.vdb", good.substr(0, good.size() / 2));
  writeFile(dir + "/header_only.vdb", good.substr(0, 40));
  writeFile(dir + "/empty.vdb", "");
  writeFile(dir + "/magic.vdb", "this is not an OpenVDB file at all, just text\n" + good.substr(64));
  std::string flipped = good;
  for (std::size_t i = 8; i < flipped.size(); i += 7) flipped[i] = char(flipped[i] ^ 0x5a);
  writeFile(dir + "/corrupt.vdb", flipped);

  auto far = openvdb::FloatGrid::create(0.0f);  // voxels at both ends of the int32 range
  far->setName("density");
  far->tree().setValue(openvdb::Coord(std::numeric_limits<int>::max() - 1, 0, 0), 1.0f);
  far->tree().setValue(openvdb::Coord(std::numeric_limits<int>::min() + 1, 0, 0), 1.0f);
  openvdb::io::File(dir + "/absurd_box.vdb").write({far});
  auto huge = blockGrid();
  huge->setTransform(openvdb::math::Transform::createLinearTransform(1e308));  // box: inf
  openvdb::io::File(dir + "/absurd_voxel.vdb").write({huge});

  for (const std::string name : {"truncated", "header_only", "empty", "magic", "corrupt",
                                 "absurd_box", "absurd_voxel"}) {
    const std::string file = name + ".vdb";
    expectError([&] { scenes::parseScene(volumeScene(file), dir + "/scene.json"); }, file, name);
    writeFile(dir + "/" + name + ".json", volumeScene(file));
    std::string out;
    const int code = hardcases::run(kBinary + " render -q " + dir + "/" + name + ".json -o " +
                                        dir + "/" + name + ".png", out);
    EXPECT_EQ(code, 1) << name << ": " << out;
    EXPECT_NE(out.find("mfrt: error:"), std::string::npos) << name << ": " << out;
    EXPECT_FALSE(fs::exists(dir + "/" + name + ".png"));
  }
  EXPECT_NO_THROW(scenes::parseScene(volumeScene("good.vdb"), dir + "/scene.json"));
}

// Case 20. Malformed meshes: bad indices, NaN vertices, a one-index face, a stray group at the
// end. Bad data is an error naming the file; a trailing empty group is harmless.
TEST(HardInput, Case20MalformedMeshesGiveAClearError) {
  const std::string dir = tempDir("case20");
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  struct Case { std::string name, text; bool ok; };
  const std::vector<Case> cases = {
      {"bad_index.obj", tri + "f 1 2 9\n", false},
      {"negative_index.obj", tri + "f 1 2 -7\n", false},
      {"nan_vertex.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", false},
      {"inf_vertex.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", false},
      {"one_index.obj", tri + "f 1\n", false},
      {"no_faces.obj", tri, false},
      {"stray_group.obj", tri + "f 1 2 3\ng stray\n", true},
      {"garbage.obj", "\x01\x02\x03 binary \xff\xfe garbage\n", false},
      {"bad_index.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", false},
      // Found by the mesh fuzzer: assimp loops forever on a PLY header without end_header.
      {"no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 1\npr 0\n0 1 0\n3 0 1 2\n", false},
      // Found by the mesh fuzzer: a face list of count 0 made assimp's Triangulate abort.
      {"empty_face.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                         "end_header\n0 0 0\n1 0 0\n0 1 0\n0  1 2\n", false},
      {"truncated.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
                        "end_header\n\x01\x02", false},
  };
  for (const Case& c : cases) {
    const std::string path = dir + "/" + c.name;
    writeFile(path, c.text);
    if (c.ok) {
      EXPECT_NO_THROW({
        const core::TriangleMesh m = scenes::loadMeshFile(path);
        EXPECT_EQ(m.indices.size(), 3u);
      }) << c.name;
    } else {
      expectError([&] { scenes::loadMeshFile(path); }, c.name, c.name);
    }
  }
}

// Case 21. Every kind of wrong scene value, deep nesting, huge numbers, 0x0 and enormous
// resolutions and tessellations: a SceneError with the JSON pointer, before rendering.
TEST(HardInput, Case21WrongSceneValuesGiveAClearErrorBeforeRendering) {
  const std::string cam = R"("camera": { "position": [0, 0, 3] })";
  const std::string quad = R"("meshes": [ { "procedural": { "type": "quad" } } ])";
  struct Case { std::string text, needle; };
  const std::vector<Case> cases = {
      {"", "malformed JSON"},
      {"[]", "expected an object"},
      {std::string(100000, '[') + std::string(100000, ']'), "nested deeper"},
      {[] {
         std::string t = R"({ "camera": )";
         for (int i = 0; i < 5000; ++i) t += R"({"a": )";
         return t + "1" + std::string(5001, '}');
       }(), "nested deeper"},
      {"{" + cam + "}", "neither a volume nor meshes"},
      {R"({ "camera": { "position": [0, 0, 1e400] }, )" + quad + "}", "1e400"},
      {R"({ "camera": { "position": [0, 0, 3], "resolution": [0, 0] }, )" + quad + "}", "/camera/resolution/0"},
      {R"({ "camera": { "position": [0, 0, 3], "resolution": [1e9, 1e9] }, )" + quad + "}", "/camera/resolution/0"},
      {R"({ "camera": { "position": [0, 0, 3], "resolution": [64.5, 64] }, )" + quad + "}", "/camera/resolution/0"},
      {R"({ "camera": { "position": [0, 0, 3], "resolution": [64] }, )" + quad + "}", "/camera/resolution"},
      {R"({ "camera": { "position": [0, 0, 3], "fovY": 180 }, )" + quad + "}", "/camera/fovY"},
      {R"({ "camera": { "position": [0, 0, 3], "lookAt": [0, 0, 3] }, )" + quad + "}", "/camera"},
      {R"({ "camera": { "position": "here" }, )" + quad + "}", "/camera/position"},
      {R"({ "camera": { "position": [0, 0, 3], "zoom": 2 }, )" + quad + "}", "zoom"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "torus", "majorSegments": 1e9 } } ] })", "/meshes/0/procedural/majorSegments"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "sphere", "segments": 4096 } } ] })", "/meshes/0/procedural/segments"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "sphere", "segments": 4000000000000 } } ] })", "/meshes/0/procedural/segments"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "sphere", "segments": -3 } } ] })", "/meshes/0/procedural/segments"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "quad", "size": 1e308 }, "transform": { "scale": 1e308 } } ] })", "/meshes/0"},
      {"{" + cam + R"(, "meshes": [ { "procedural": { "type": "quad" }, "transform": { "rotate": [30, 0, 0, 0] } } ] })", "/meshes/0/transform/rotate"},
      {"{" + cam + R"(, "meshes": {} })", "/meshes"},
      {"{" + cam + R"(, "volume": { "procedural": { "type": "box", "voxelSize": 1e-9 },
          "transferFunction": { "color": [[0, 1, 1, 1]], "opacity": [[0, 1]] } } })", "voxel"},
      {"{" + cam + R"(, "volume": { "procedural": { "type": "box", "lower": [-1e300, 0, 0], "upper": [1e300, 1, 1] },
          "transferFunction": { "color": [[0, 1, 1, 1]], "opacity": [[0, 1]] } } })", "voxel"},
      {"{" + cam + R"(, )" + quad + R"(, "integrator": { "step": 0 } })", "/integrator/step"},
      {"{" + cam + R"(, )" + quad + R"(, "integrator": { "maxSubdivisionDepth": 1e20 } })", "/integrator/maxSubdivisionDepth"},
      {"{" + cam + R"(, )" + quad + R"(, "integrator": { "maxSamplesPerRay": -1 } })", "/integrator/maxSamplesPerRay"},
      {"{" + cam + R"(, )" + quad + R"(, "integrator": { "terminationTransparency": 1 } })", "/integrator/terminationTransparency"},
      {"{" + cam + R"(, )" + quad + R"(, "background": [0, 0, 2] })", "/background"},
      {"{" + cam + R"(, )" + quad + R"(, "output": { "aovs": ["depth"] } })", "/output/aovs/0"},
  };
  for (const Case& c : cases)
    expectError([&] { scenes::parseScene(c.text, "bad.json"); }, c.needle, c.text.substr(0, 120));
}

// Case 22. An unwritable output path fails before rendering; a write that fails half-way
// (file size limit) leaves the existing image intact and no temporary file behind.
TEST(HardInput, Case22FailedWritesLeaveTheOldImageIntact) {
  const std::string dir = tempDir("case22");
  expectError([&] { core::checkOutputPath(dir + "/no/such/dir/out.png"); }, "out.png", "missing dir");
  expectError([&] { core::checkOutputPath(dir + "/out.tiff"); }, "out.tiff", "extension");
  const core::Film film(64, 64);
  expectError([&] { core::writeImage(film, dir + "/missing/out.exr", Vec3(0.0f), {}); }, "out.exr", "write");

  const std::string scene = dir + "/scene.json";
  writeFile(scene, R"({ "camera": { "position": [0, 0, 3], "resolution": [256, 256] },
    "meshes": [ { "procedural": { "type": "sphere" } } ] })");
  writeFile(dir + "/old.exr", "the old image");
  std::string out;
  // SIGXFSZ ignored, so the writer sees EFBIG and must clean up itself.
  const int code = hardcases::run("/bin/bash -c \"trap '' XFSZ; ulimit -f 8; exec " + kBinary +
                                      " render -q " + scene + " -o " + dir + "/old.exr\"", out);
  EXPECT_NE(code, 0) << out;
  EXPECT_EQ(readFile(dir + "/old.exr"), "the old image");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename().string()[0] == '.';
  EXPECT_EQ(files, 0) << "a temporary file was left behind";

  const int unwritable = hardcases::run(kBinary + " render -q " + scene + " -o " + dir + "/none/x.png", out);
  EXPECT_EQ(unwritable, 1) << out;
  EXPECT_NE(out.find("x.png"), std::string::npos) << out;
}

// Case 15, the CLI side: rays whose step is below the resolution of t are reported.
TEST(HardInput, Case15FarOriginIsWarnedByTheCli) {
  const std::string dir = tempDir("case15");
  writeFile(dir + "/far.json", R"({
    "camera": { "position": [0, 0, 1e17], "fovY": 1e-15, "resolution": [4, 4] },
    "volume": { "procedural": { "type": "box", "voxelSize": 0.1 },
                "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]] } } })");
  std::string out;
  const int code = hardcases::run(kBinary + " render -q " + dir + "/far.json -o " + dir + "/far.exr", out);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("warning: 16 rays had a step below the resolution of t"), std::string::npos) << out;
}

}  // namespace
}  // namespace mfrt
