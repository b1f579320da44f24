// `mfrt convert` and `mfrt info` through the real binary (MFRT_BINARY): a raw file written
// here is converted to a two-grid .vdb and listed; bad input gives a message naming the
// file, a non-zero exit code and no output file.
#include <gtest/gtest.h>

#include "tests/tools/run_mfrt.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;

using mfrt::testing::RunResult;
using mfrt::testing::runMfrt;

class ConvertInfoCli : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("mfrt-convert-cli-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }
  std::string path(const std::string& name) const { return (m_dir / name).string(); }
  /// 4x3x2 uint16 big-endian: voxel n holds n * 10, so only voxel 0 is background.
  std::string writeRaw(const std::string& name) {
    std::ofstream out(path(name), std::ios::binary);
    for (int n = 0; n < 24; ++n) {
      const std::uint16_t v = std::uint16_t(n * 10);
      const char bytes[2] = {char(v >> 8), char(v & 0xff)};
      out.write(bytes, 2);
    }
    return path(name);
  }
  fs::path m_dir;
};

TEST_F(ConvertInfoCli, ConvertThenInfoListsTheGrids) {
  const std::string raw = writeRaw("a.raw");
  RunResult r = runMfrt("convert -o " + path("a.vdb") + " ct=" + raw + " copy=" + raw +
                        " --dims 4x3x2 --type uint16 --endian big --spacing 2,2,3 --units mm");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("ct <- "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("23 active voxels"), std::string::npos) << r.output;

  r = runMfrt("info " + path("a.vdb"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const char* expected :
       {"2 grids", "[0] ct", "[1] copy", "type int32", "23 active voxels", "voxel size 2 x 2 x 3",
        "index bounds (0,0,0)-(3,2,1)", "world bounds (-1,-1,-1.5)-(7,5,4.5)", "values 10 .. 230",
        "units: mm", "source_file: " }) {
    EXPECT_NE(r.output.find(expected), std::string::npos) << "missing '" << expected << "' in\n"
                                                         << r.output;
  }
  // Only the .raw and the .vdb remain: the temporary file was renamed.
  int files = 0;
  for (auto& e : fs::directory_iterator(m_dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
}

// -o X.nvdb writes NanoVDB; info and a scene read it like the .vdb of the same input.
TEST_F(ConvertInfoCli, NanoVdbRoundTrip) {
  const std::string raw = writeRaw("a.raw");
  for (const char* out : {"a.vdb", "a.nvdb"}) {
    const RunResult r = runMfrt("convert -q -o " + path(out) + " ct=" + raw +
                                " --dims 4x3x2 --type uint16 --endian big --spacing 2,2,3 --float");
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  std::ifstream in(path("a.nvdb"), std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic, 8), "NanoVDB0");
  const RunResult info = runMfrt("info " + path("a.nvdb"));
  ASSERT_EQ(info.exitCode, 0) << info.output;
  for (const char* expected : {"1 grid", "[0] ct", "type float", "23 active voxels", "voxel size 2 x 2 x 3",
                               "index bounds (0,0,0)-(3,2,1)", "world bounds (-1,-1,-1.5)-(7,5,4.5)",
                               "values 10 .. 230"})
    EXPECT_NE(info.output.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << info.output;
  // The same scene over either file: the same work, sample for sample.
  nlohmann::json counts[2];
  for (int i = 0; i < 2; ++i) {
    const std::string file = i == 0 ? "a.vdb" : "a.nvdb";
    std::ofstream(path("s.json")) << R"({"camera": {"position": [3, 2, 20], "lookAt": [3, 2, 1.5], "resolution": [12, 8]},
      "volume": {"file": ")" + file + R"(", "grid": "ct", "transferFunction": {"range": [0, 230],
                 "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]]}}})";
    const RunResult r = runMfrt("render " + path("s.json") + " -q -o " + path("s.png") + " --stats " + path("st.json"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::ifstream st(path("st.json"));
    counts[i] = nlohmann::json::parse(st)["counts"];
  }
  EXPECT_EQ(counts[0], counts[1]);
  EXPECT_GT(counts[1]["samples"].get<double>(), 0.0);
}

TEST_F(ConvertInfoCli, ErrorsNameTheFileAndWriteNothing) {
  RunResult r = runMfrt("convert -o " + path("b.vdb") + " t1=" + path("missing.nii.gz"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("missing.nii.gz: no such file"), std::string::npos) << r.output;
  const std::string raw = writeRaw("a.raw");
  r = runMfrt("convert -o " + path("b.vdb") + " ct=" + raw + " --dims 4x3x3 --type uint16");
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("expected"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a.raw"), std::string::npos) << r.output;
  r = runMfrt("convert -o " + path("b.vdb") + " ct=" + raw);  // raw without --dims/--type
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("--dims"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("b.vdb")));
  r = runMfrt("info " + path("none.vdb"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("none.vdb"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// NRRD, MetaImage, MGH and VTI through the binary: a good file converts and `mfrt info` shows
// its transform; a malformed header fails with the file and the key, exit 1, no output.
TEST_F(ConvertInfoCli, MedicalFormatsConvertAndBadHeadersNameTheKey) {
  std::string data;
  for (int n = 0; n < 8; ++n) data += char(n * 10);
  const std::string nrrd = path("a.nrrd");
  std::ofstream(nrrd, std::ios::binary)
      << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspace: RAS\n"
         "space directions: (2,0,0) (0,2,0) (0,0,3)\nspace origin: (1,2,3)\nencoding: raw\n\n" << data;
  const std::string mha = path("b.mha");
  std::ofstream(mha, std::ios::binary)
      << "NDims = 3\nDimSize = 2 2 2\nElementSpacing = 2 2 3\nOffset = -1 -2 3\n"
         "TransformMatrix = -1 0 0 0 -1 0 0 0 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" << data;
  RunResult r = runMfrt("convert -o " + path("a.vdb") + " n=" + nrrd + " m=" + mha);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("(nrrd raw)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(metaimage raw)"), std::string::npos) << r.output;
  r = runMfrt("info " + path("a.vdb"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("world bounds (0,1,1.5)-(4,5,7.5)"), std::string::npos) << r.output;

  const std::string bad = path("bad.nrrd");
  std::ofstream(bad, std::ios::binary) << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 two 2\nencoding: raw\n\n" << data;
  r = runMfrt("convert -o " + path("b.vdb") + " d=" + bad);
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find(bad + ": line 4: field 'sizes'"), std::string::npos) << r.output;
  const std::string mgz = path("c.mgz");
  std::ofstream(mgz, std::ios::binary) << "not gzip";
  r = runMfrt("convert -o " + path("b.vdb") + " d=" + mgz);
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find(mgz + ": not gzip data"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("b.vdb")));
}

}  // namespace
