// Issue 9, "Data and input" (cases 17-22): hostile volumes, tables, meshes, scene files and
// output paths give one clear error (mfrt::Error naming the file, non-zero exit from the CLI),
// never a crash, a hang, a huge allocation or a half-written image. Where the scene loader
// tests (tests/scenes/scene_loader_test.cpp, tests/tools/cli_test.cpp) already cover a kind
// of wrong value it is not repeated. Index: tests/hardcases/README.md.
#include <gtest/gtest.h>

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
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

// Case 19, lengths and offsets. OpenVDB allocates the sizes it reads (strings, metadata
// values, the descriptor vector, delayed-load tables) before it can tell they are wrong; the
// structure check (volume/vdb_file_impl.h) refuses each one the file cannot hold, so these
// give an IoError naming the file at once, not a multi-gigabyte allocation. Built from a good
// two-grid file by patching one field each (positions found by searching the bytes).
void patch32(std::string& bytes, std::size_t at, std::uint32_t v) {
  ASSERT_LE(at + 4, bytes.size());
  std::memcpy(&bytes[at], &v, 4);
}

void patch64(std::string& bytes, std::size_t at, std::int64_t v) {
  ASSERT_LE(at + 8, bytes.size());
  std::memcpy(&bytes[at], &v, 8);
}

/// Offset of the uint32 length in front of the OpenVDB string `s` (the n-th occurrence).
/// Reading the corrupt `file` (case `name`) throws IoError naming the file and `needle`.
void expectIoErrorNaming(const std::string& file, const std::string& name, const std::string& needle) {
  try {
    volume::VolumeBuilder::gridNames(file);
    ADD_FAILURE() << name << ": no error";
  } catch (const IoError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << name << ": " << what;
    EXPECT_NE(what.find(needle), std::string::npos) << name << ": '" << what << "' lacks '" << needle << "'";
  } catch (const std::exception& e) {
    ADD_FAILURE() << name << ": not an IoError: " << e.what();
  }
}

std::size_t lengthOf(const std::string& bytes, const std::string& s, int n = 0) {
  std::string prefixed(4, '\0');
  const std::uint32_t len = std::uint32_t(s.size());
  std::memcpy(&prefixed[0], &len, 4);
  prefixed += s;
  std::size_t at = bytes.find(prefixed);
  while (n-- > 0 && at != std::string::npos) at = bytes.find(prefixed, at + 1);
  EXPECT_NE(at, std::string::npos) << "'" << s << "' not in the file";
  return at == std::string::npos ? bytes.size() : at;
}

TEST(HardInput, Case19CorruptLengthsCountsAndOffsetsGiveAnIoError) {
  openvdb::initialize();
  const std::string dir = tempDir("case19_lengths");
  auto second = blockGrid(0.5f);
  second->setName("second");
  second->insertMeta("note", openvdb::StringMetadata("a string value"));
  openvdb::MetaMap fileMeta;
  fileMeta.insertMeta("creator", openvdb::StringMetadata("case19"));
  openvdb::io::File(dir + "/good.vdb").write({blockGrid(), second}, fileMeta);
  const std::string good = readFile(dir + "/good.vdb");
  constexpr std::uint32_t kHuge32 = 0xfffffff0u;
  constexpr std::size_t kHeader = 8 + 4 + 8 + 1 + 36;  // magic, versions, offsets flag, uuid

  struct Case { std::string name, needle; std::string bytes; };
  std::vector<Case> cases;
  const auto add = [&](const std::string& name, const std::string& needle, auto change) {
    Case c{name, needle, good};
    change(c.bytes);
    cases.push_back(std::move(c));
  };
  add("file_meta_count", "entries cannot fit", [&](std::string& b) { patch32(b, kHeader, 0x7fffffff); });
  add("file_meta_string", "claims 4294967280 bytes",
      [&](std::string& b) { patch32(b, lengthOf(b, "case19"), kHuge32); });
  add("grid_name", "grid name claims", [&](std::string& b) { patch32(b, lengthOf(b, "density"), kHuge32); });
  add("grid_type", "grid type name claims",
      [&](std::string& b) { patch32(b, lengthOf(b, "Tree_float_5_4_3"), kHuge32); });
  add("meta_name", "metadata name claims", [&](std::string& b) { patch32(b, lengthOf(b, "note"), kHuge32); });
  add("meta_value", "metadata value claims", [&](std::string& b) {
    patch32(b, lengthOf(b, "a string value") , kHuge32);  // the string's byte count
  });
  add("transform_name", "transform type name claims", [&](std::string& b) {
    patch32(b, lengthOf(b, openvdb::math::UniformScaleMap::mapType(), 1), kHuge32);
  });
  add("grid_count", "grid count", [&](std::string& b) {
    // The grid count follows the file metadata, right before the first descriptor's name.
    patch32(b, lengthOf(b, "density") - 4, 0x7fffffff);
  });
  add("negative_grid_count", "grid count", [&](std::string& b) {
    patch32(b, lengthOf(b, "density") - 4, 0x80000000u);
  });
  const auto offsets = [&](const std::string& b) {  // the first descriptor's three offsets
    return lengthOf(b, "Tree_float_5_4_3") + 4 + 16 + 4;  // type name, empty parent name
  };
  add("end_past_file", "inconsistent stream offsets",
      [&](std::string& b) { patch64(b, offsets(b) + 16, std::int64_t(1) << 40); });
  add("grid_pos_moved", "inconsistent stream offsets",
      [&](std::string& b) { patch64(b, offsets(b), 3); });
  add("blocks_after_end", "inconsistent stream offsets",
      [&](std::string& b) { patch64(b, offsets(b) + 8, std::int64_t(good.size()) + 1); });
  if (good.find(openvdb::io::DelayedLoadMetadata::staticTypeName()) != std::string::npos)
    add("delayed_load_count", "leaf nodes", [&](std::string& b) {
      // Type name, then the value's byte count, then the leaf count.
      patch32(b, lengthOf(b, openvdb::io::DelayedLoadMetadata::staticTypeName()) + 4 + 13 + 4,
              0x7fffffff);
    });
  add("old_version", "older than", [&](std::string& b) { patch32(b, 8, 100); });

  for (const Case& c : cases) {
    const std::string file = dir + "/" + c.name + ".vdb";
    writeFile(file, c.bytes);
    expectIoErrorNaming(file, c.name, c.needle);
    std::string out;
    EXPECT_EQ(hardcases::run(kBinary + " info " + file, out), 1) << c.name << ": " << out;
    EXPECT_NE(out.find("mfrt: error:"), std::string::npos) << c.name << ": " << out;
  }
  EXPECT_EQ(volume::VolumeBuilder::gridNames(dir + "/good.vdb"), (std::vector<std::string>{"density", "second"}));
}

// Case 19, the check never refuses a good file: every grid type mfrt reads, every compression
// OpenVDB writes (none, zip, blosc, active-mask, half floats), instanced grids (a shared tree),
// and a file written by io::Stream (no stream offsets) load with their grids in order.
TEST(HardInput, Case19StructureCheckAcceptsGoodFilesOfEveryKind) {
  openvdb::initialize();
  const std::string dir = tempDir("case19_good");
  auto f = blockGrid(0.25f);
  auto half = blockGrid(0.5f);
  half->setName("half");
  half->setSaveFloatAsHalf(true);
  auto instance = openvdb::FloatGrid::create(f->treePtr());  // shares f's tree
  instance->setName("instance");
  instance->setTransform(f->transform().copy());
  auto d = openvdb::DoubleGrid::create(0.0);
  d->setName("double");
  d->tree().setValue(openvdb::Coord(3, -2, 1), 2.5);
  auto i = openvdb::Int32Grid::create(0);
  i->setName("int32");
  i->tree().fill(openvdb::CoordBBox(openvdb::Coord(-20), openvdb::Coord(20)), 7);  // tiles too
  auto b = openvdb::BoolGrid::create(false);
  b->setName("bool");
  b->tree().setValue(openvdb::Coord(1, 2, 3), true);
  auto m = openvdb::MaskGrid::create();
  m->setName("mask");
  m->tree().setValueOn(openvdb::Coord(4, 5, 6));
  auto v = openvdb::Vec3SGrid::create();
  v->setName("vec3s");
  v->tree().setValue(openvdb::Coord(0), openvdb::Vec3s(1, 2, 3));
  v->insertMeta("vector", openvdb::Vec3DMetadata(openvdb::Vec3d(1, 2, 3)));
  v->insertMeta("matrix", openvdb::Mat4DMetadata(openvdb::Mat4d::identity()));
  // The tree walk's other modelled types, half floats of every real type, other transform maps,
  // and inactive values that select each io::readCompressedValues flag (+-background, one or
  // two other inactive values, more).
  auto l = openvdb::Int64Grid::create(0);
  l->setName("int64");
  l->tree().setValue(openvdb::Coord(-100, 7, 300), 1 << 20);
  auto vd = openvdb::Vec3DGrid::create();
  vd->setName("vec3d");
  vd->tree().setValue(openvdb::Coord(9, 9, 9), openvdb::Vec3d(1, 2, 3));
  vd->setTransform(openvdb::math::Transform::createLinearTransform(
      openvdb::math::Mat4d(1.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 2.0, 3.0, 1.0)));  // affine
  auto vi = openvdb::Vec3IGrid::create();
  vi->setName("vec3i");
  vi->tree().setValue(openvdb::Coord(1), openvdb::Vec3i(4, 5, 6));
  auto hd = d->deepCopy();
  hd->setName("half_double");
  hd->setSaveFloatAsHalf(true);
  auto hv = v->deepCopy();
  hv->setName("half_vec3s");
  hv->setSaveFloatAsHalf(true);
  auto hvd = vd->deepCopy();
  hvd->setName("half_vec3d");
  hvd->setSaveFloatAsHalf(true);
  hvd->setTransform(openvdb::math::Transform::createFrustumTransform(
      openvdb::BBoxd(openvdb::Vec3d(0), openvdb::Vec3d(10)), 0.5, 2.0, 0.1));
  auto inactive = openvdb::FloatGrid::create(2.0f);
  inactive->setName("inactive");
  {
    auto acc = inactive->getAccessor();
    const float offs[][2] = {{-2, -2}, {-2, 2}, {-2, 7}, {7, 7}, {7, 8}, {3, 4}};
    for (int n = 0; n < 6; ++n) {
      const openvdb::Coord o(n * 8, 0, 0);
      acc.setValue(o, 1.0f);
      acc.setValueOff(o.offsetBy(1, 0, 0), offs[n][0]);
      acc.setValueOff(o.offsetBy(2, 0, 0), offs[n][1]);
      if (n == 5) acc.setValueOff(o.offsetBy(3, 0, 0), 5.0f);
    }
    inactive->tree().addTile(2, openvdb::Coord(4096), 9.0f, false);  // an internal-node tile
    inactive->tree().addTile(1, openvdb::Coord(-128), 3.0f, true);
  }
  auto hinactive = inactive->deepCopy();
  hinactive->setName("half_inactive");
  hinactive->setSaveFloatAsHalf(true);
  auto empty = openvdb::FloatGrid::create(1.0f);
  empty->setName("empty");
  const openvdb::GridPtrVec grids{f, half, instance, d, i, b, m, v, l, vd, vi, hd, hv, hvd,
                                  inactive, hinactive, empty};
  const std::vector<std::string> names{"density", "half", "instance", "double", "int32", "bool",
                                       "mask", "vec3s", "int64", "vec3d", "vec3i", "half_double",
                                       "half_vec3s", "half_vec3d", "inactive", "half_inactive",
                                       "empty"};
  using openvdb::io::COMPRESS_ACTIVE_MASK;
  using openvdb::io::COMPRESS_BLOSC;
  using openvdb::io::COMPRESS_NONE;
  using openvdb::io::COMPRESS_ZIP;
  for (const std::uint32_t compression : std::vector<std::uint32_t>{COMPRESS_NONE, COMPRESS_ZIP, COMPRESS_BLOSC, COMPRESS_ACTIVE_MASK,
           COMPRESS_ZIP | COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK}) {
    const std::string path = dir + "/c" + std::to_string(compression) + ".vdb";
    openvdb::io::File file(path);
    file.setCompression(compression);
    file.write(grids);
    file.close();
    EXPECT_EQ(volume::VolumeBuilder::gridNames(path), names) << "compression " << compression;
  }
  {
    std::ofstream os(dir + "/stream.vdb", std::ios::binary);
    openvdb::io::Stream(os).write(grids);
  }
  EXPECT_EQ(volume::VolumeBuilder::gridNames(dir + "/stream.vdb"), names);
  std::string out;
  EXPECT_EQ(hardcases::run(kBinary + " info " + dir + "/stream.vdb", out), 0) << out;
}

// Case 19, the tree walk: OpenVDB 10.0.1 reads a blosc/zip chunk stored uncompressed (int64
// header n <= 0) straight into the node's value buffer, -n bytes, before it compares -n with
// the buffer's size: a heap overflow with file bytes (found by fuzzing). The structure check
// now computes every chunk's exact size from the node masks and refuses a different one, and
// any chunk or count the rest of the file cannot hold. Built from good files by patching the
// first leaf's chunk header (at the block position: the leaf's value mask, its value flag).
TEST(HardInput, Case19UncompressedChunkOfTheWrongSizeIsAnIoError) {
  openvdb::initialize();
  const std::string dir = tempDir("case19_chunks");
  using openvdb::io::COMPRESS_BLOSC;
  using openvdb::io::COMPRESS_ZIP;
  struct Case {
    std::string name;
    std::uint32_t compression;
    std::int64_t n;
    std::string needle;
    std::uint32_t version = 0;  // patched in if not 0
  };
  const std::vector<Case> cases{
      {"blosc_raw_longer", COMPRESS_BLOSC, -(512 * 4 + 4),
       "grid 'density': leaf node stores an uncompressed chunk of 2052 bytes where its 512 values take 2048"},
      {"zip_raw_longer", COMPRESS_ZIP, -(std::int64_t(1) << 40), "uncompressed chunk of 1099511627776 bytes"},
      {"blosc_raw_shorter", COMPRESS_BLOSC, -4, "uncompressed chunk of 4 bytes"},
      {"blosc_raw_min", COMPRESS_BLOSC, std::numeric_limits<std::int64_t>::min(), "uncompressed chunk of 9223372036854775808"},
      {"blosc_huge", COMPRESS_BLOSC, std::int64_t(1) << 36,
       "grid 'density': leaf node compressed values claims 68719476736 bytes"},
      {"zip_huge", COMPRESS_ZIP, std::int64_t(1) << 36, "leaf node compressed values claims"},
      // OpenVDB 10 warns about a newer format version and reads the file as its own (found by
      // fuzzing: a version of 56065 skipped the walk and overflowed).
      {"future_version", COMPRESS_BLOSC, -(512 * 4 + 4), "uncompressed chunk of 2052 bytes", 56065},
  };
  for (const Case& c : cases) {
    const std::string good = dir + "/good" + std::to_string(c.compression) + ".vdb";
    openvdb::io::File out(good);
    out.setCompression(c.compression);
    out.write({blockGrid(0.25f)});
    out.close();
    ASSERT_EQ(volume::VolumeBuilder::gridNames(good), std::vector<std::string>{"density"});
    std::string bytes = readFile(good);
    std::int64_t blockPos = 0;
    std::memcpy(&blockPos, &bytes[lengthOf(bytes, "Tree_float_5_4_3") + 4 + 16 + 4 + 8], 8);
    patch64(bytes, std::size_t(blockPos) + 64 + 1, c.n);
    if (c.version) patch32(bytes, 8, c.version);
    const std::string file = dir + "/" + c.name + ".vdb";
    writeFile(file, bytes);
    expectIoErrorNaming(file, c.name, c.needle);
    std::string outText;
    EXPECT_EQ(hardcases::run(kBinary + " info " + file, outText), 1) << c.name << ": " << outText;
    EXPECT_NE(outText.find("mfrt: error:"), std::string::npos) << c.name << ": " << outText;
  }
}

// Case 19, a transform OpenVDB cannot invert (|det| < 3e-15: a corrupt scale, or voxels below
// ~1.4e-5): an error naming the field, not an exception escaping from the NanoVDB conversion.
TEST(HardInput, Case19NearlySingularTransformIsAClearError) {
  openvdb::initialize();
  const std::string dir = tempDir("case19_singular");
  // OpenVDB will not build such a map, but reads one: patch the scale (the first Vec3d after
  // the map's type name) of a good file to 1e-6.
  openvdb::io::File(dir + "/good.vdb").write({blockGrid()});
  std::string bytes = readFile(dir + "/good.vdb");
  const std::size_t scale = lengthOf(bytes, openvdb::math::UniformScaleMap::mapType()) + 4 +
                            openvdb::math::UniformScaleMap::mapType().size();
  for (int a = 0; a < 3; ++a) {
    double v = 0.0;
    std::memcpy(&v, &bytes[scale + 8 * std::size_t(a)], 8);
    ASSERT_EQ(v, 0.1);
    v = 1e-6;
    std::memcpy(&bytes[scale + 8 * std::size_t(a)], &v, 8);
  }
  writeFile(dir + "/tiny_voxels.vdb", bytes);
  expectError([&] { scenes::parseScene(volumeScene("tiny_voxels.vdb"), dir + "/scene.json"); },
              "singular", "tiny voxels");
  writeFile(dir + "/tiny.json", volumeScene("tiny_voxels.vdb"));
  std::string out;
  EXPECT_EQ(hardcases::run(kBinary + " render -q " + dir + "/tiny.json -o " + dir + "/tiny.png", out), 1) << out;
  EXPECT_NE(out.find("mfrt: error:"), std::string::npos) << out;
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
      {"{" + cam + R"(, )" + quad + R"(, "output": { "aovs": ["zdepth"] } })", "/output/aovs/0"},
  };
  for (const Case& c : cases)
    expectError([&] { scenes::parseScene(c.text, "bad.json"); }, c.needle, c.text.substr(0, 120));
}

// Case 22. An unwritable output path fails before rendering; a write that fails half-way
// (file size limit) leaves the existing image intact and no temporary file behind.
TEST(HardInput, Case22FailedWritesLeaveTheOldImageIntact) {
  const std::string dir = tempDir("case22");
  expectError([&] { core::checkOutputPath(dir + "/no/such/dir/out.png"); }, "out.png", "missing dir");
  expectError([&] { core::checkOutputPath(dir + "/out.webm"); }, "out.webm", "extension");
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
