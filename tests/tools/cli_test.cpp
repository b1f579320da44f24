// The `mfrt` executable on bad input: a clear message, a non-zero exit code, and no
// output file created or overwritten. Runs the real binary (MFRT_BINARY).
#include <gtest/gtest.h>

#include "tests/tools/run_mfrt.h"
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;

using mfrt::testing::RunResult;
using mfrt::testing::runMfrt;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("mfrt-cli-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }
  std::string path(const std::string& name) const { return (m_dir / name).string(); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  fs::path m_dir;
};

const std::string kGoodScene = R"({
  "camera": {"position": [0, 0, 4], "resolution": [16, 12]},
  "volume": {"procedural": {"type": "blobs", "voxelSize": 0.1, "blobs": [{"center": [0, 0, 0], "radius": 0.5}]},
             "transferFunction": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.2]]}}
})";

TEST_F(Cli, RendersPngAndExr) {
  const std::string scene = write("s.json", kGoodScene);
  RunResult r = runMfrt("render " + scene + " -o " + path("a.png") + " --threads 1");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("a.png")));
  EXPECT_NE(r.output.find("rays"), std::string::npos) << r.output;
  r = runMfrt("render " + scene + " -o " + path("a.exr") + " --resolution 8x4");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("a.exr")));
  // No temporary files left behind.
  int files = 0;
  for (auto& e : fs::directory_iterator(m_dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 3);
}

TEST_F(Cli, BadSceneFailsWithoutTouchingOutput) {
  write("out.png", "old image");
  const std::string scene = write("bad.json", R"({"camera": {"position": [0, 0, 4], "fovy": 30}})");
  const RunResult r = runMfrt("render " + scene + " -o " + path("out.png"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("/camera/fovy"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  std::ifstream in(path("out.png"));
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "old image");
}

TEST_F(Cli, MissingSceneFile) {
  const RunResult r = runMfrt("render " + path("none.json") + " -o " + path("x.png"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("not found"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, UnwritableOutputFailsBeforeRendering) {
  const std::string scene = write("s.json", kGoodScene);
  RunResult r = runMfrt("render " + scene + " -o " + path("no/such/dir/x.png"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  r = runMfrt("render " + scene + " -o " + path("x.webm"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("unsupported output format"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("x.webm")));
}

TEST_F(Cli, BadResolutionAndHelp) {
  const std::string scene = write("s.json", kGoodScene);
  EXPECT_NE(runMfrt("render " + scene + " --resolution 0x5 -o " + path("x.png")).exitCode, 0);
  const RunResult help = runMfrt("render --help");
  EXPECT_EQ(help.exitCode, 0);
  EXPECT_NE(help.output.find("--resolution"), std::string::npos);
}

TEST_F(Cli, VersionAndHelpWithDefaults) {
  const RunResult v = runMfrt("--version");
  EXPECT_EQ(v.exitCode, 0) << v.output;
  EXPECT_EQ(v.output.rfind("mfrt 0.", 0), 0u) << v.output;  // "mfrt <project version>"
  // Defaults are shown next to the options (CLI11 prints "=VALUE" after the type).
  const RunResult help = runMfrt("render --help");
  EXPECT_EQ(help.exitCode, 0);
  EXPECT_NE(help.output.find("--threads INT:INT in [0 - 1024]=0"), std::string::npos) << help.output;
  const RunResult bench = runMfrt("bench --help");
  EXPECT_NE(bench.output.find("--repeat INT:INT in [1 - 1000]=5"), std::string::npos) << bench.output;
  const RunResult study = runMfrt("study --help");
  EXPECT_NE(study.output.find("=study"), std::string::npos) << study.output;  // -o default
}

TEST_F(Cli, BenchJson) {
  const std::string scene = write("s.json", kGoodScene);
  const RunResult r = runMfrt("bench " + scene + " --json --repeat 3 --threads 1 --resolution 8x6 --spp 1");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["scene"], scene);
  EXPECT_EQ(j["resolution"], nlohmann::json::array({8, 6}));
  EXPECT_EQ(j["threads"], 1);
  EXPECT_EQ(j["runs"], 3);
  ASSERT_EQ(j["seconds"]["runs"].size(), 3u);
  const double median = j["seconds"]["median"], lo = j["seconds"]["min"], hi = j["seconds"]["max"];
  EXPECT_LE(lo, median);
  EXPECT_LE(median, hi);
  EXPECT_EQ(j["rays"], 48);  // --spp 1: one ray per pixel of the 8x6 frame
  EXPECT_GT(j["samples"].get<double>(), 0.0);
}

// The default filter refines edges by the neighbour rule; --spp N traces N rays in every pixel.
TEST_F(Cli, DefaultAntiAliasingAndSppShortcut) {
  const std::string scene = write("s.json", kGoodScene);  // 16x12, no `filter`
  const auto counts = [&](const std::string& options) {
    const RunResult r = runMfrt("render " + scene + " -q --threads 1 -o " + path("a.exr") + " --stats " +
                                path("stats.json") + " " + options);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    std::ifstream in(path("stats.json"));
    return nlohmann::json::parse(in)["counts"];
  };
  const nlohmann::json byDefault = counts("");
  EXPECT_EQ(byDefault["adaptivePixels"], 16 * 12);  // every pixel is under the neighbour rule
  EXPECT_GT(byDefault["refinedPixels"], 0);          // the blob's edge
  EXPECT_LT(byDefault["refinedPixels"], 16 * 12);
  const nlohmann::json spp16 = counts("--spp 16");
  EXPECT_EQ(spp16["rays"], 16 * 16 * 12);
  EXPECT_EQ(spp16["adaptivePixels"], 0);
  EXPECT_EQ(counts("--spp 1")["rays"], 16 * 12);
  const RunResult bad = runMfrt("render " + scene + " --spp 5 -o " + path("b.png"));
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.output.find("--spp 5: expected a square number"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(path("b.png")));
}

// Study keys are validated before the reference render: nothing is rendered or written.
TEST_F(Cli, StudyTypoFailsBeforeTheReference) {
  const std::string scene = write("s.json", kGoodScene);
  const RunResult r = runMfrt("study " + scene + " --vary integrator.stpe=1,2 --no-plot -o " + path("study"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("/integrator/stpe"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("reference:"), std::string::npos) << r.output;
}

TEST_F(Cli, MaxErrorRefusesBadTargetsBeforeRendering) {
  const std::string scene = write("s.json", kGoodScene);
  for (const std::string bad : {"-0.01", "0", "nan", "inf", "abc", "1/0", "1.5"}) {
    const RunResult r = runMfrt("render " + scene + " --max-error " + bad + " -o " + path("a.exr"));
    EXPECT_EQ(r.exitCode, 1) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--max-error '" + bad + "'"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("a.exr")));
  }
  RunResult r = runMfrt("render " + scene + " --check -o " + path("a.exr"));
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.output.find("--check needs --max-error"), std::string::npos) << r.output;
  r = runMfrt("render " + scene + " --max-error 0.01 --error-norm mean -o " + path("a.exr"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("--error-norm"), std::string::npos) << r.output;
  r = runMfrt("render " + scene + " --max-error 0.01 --spp 4 -o " + path("a.exr"));
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.output.find("--max-error with --spp"), std::string::npos) << r.output;
  r = runMfrt("render " + scene + " --max-error 0.01 --error-includes shadow --pilot-dir " + path("pilot") + " -o " +
              path("a.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("--error-includes 'shadow'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("pilot")));
  r = runMfrt("render " + scene + " --error-includes shadows -o " + path("a.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("--error-includes needs --max-error"), std::string::npos) << r.output;
  // An unwritable output fails before the pilot search.
  r = runMfrt("render " + scene + " --max-error 0.01 --pilot-dir " + path("pilot") + " -o " +
              path("missing/folder/a.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_FALSE(fs::exists(path("pilot")));
  // Finer than the reference resolves: refused before any pilot.
  r = runMfrt("render " + scene + " --max-error 1e-9 --pilot-dir " + path("pilot") + " -o " + path("a.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("below 1e-06"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("pilot")));
  EXPECT_FALSE(fs::exists(path("a.exr")));
}

TEST_F(Cli, MaxErrorChoosesRendersAndChecks) {
  const std::string scene = write("s.json", kGoodScene);
  const std::string command = "render " + scene + " --resolution 48x36 --threads 1 --max-error 1/255 --check " +
                              "--check-pixels 200 --pilot-dir " + path("pilot") + " --stats " + path("stats.json") +
                              " -o " + path("a.exr");
  RunResult r = runMfrt(command);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("pilot measured"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("within E"), std::string::npos) << r.output;
  std::ifstream in(path("stats.json"));
  const nlohmann::json stats = nlohmann::json::parse(in);
  const nlohmann::json& m = stats.at("maxError");
  EXPECT_DOUBLE_EQ(m.at("target").get<double>(), 1.0 / 255.0);
  EXPECT_LE(m.at("estimated").get<double>(), 1.0 / 255.0 / 1.25);
  EXPECT_LE(m.at("check").at("rmse").get<double>(), 1.0 / 255.0);
  EXPECT_EQ(m.at("check").at("pixels").get<int>(), 200);
  EXPECT_TRUE(m.at("settings").contains("integrator.step")) << m.dump();
  EXPECT_EQ(m.at("pilot").at("resolution"), nlohmann::json::array({48, 36}));  // small frames: the pilot is the frame
  // Again: the pilot comes from its cache.
  r = runMfrt(command);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("read from its cache"), std::string::npos) << r.output;
}

TEST_F(Cli, MaxErrorChoosesShadowsAndTheFilterWhenAsked) {
  // The blob lit and shadowed, in front of a sphere it shadows; E covers the shadows and the
  // image plane: the choice names both, --check measures against converged shadow rays and
  // the pixel-area filter.
  const std::string scene = write("lit.json", R"({
  "camera": {"position": [0, 0, 4], "resolution": [16, 12]},
  "volume": {"procedural": {"type": "blobs", "voxelSize": 0.1, "blobs": [{"center": [0, 0.3, 0], "radius": 0.5}]},
             "transferFunction": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.3]]},
             "lighting": {"emissive": 0.3, "diffuse": 0.9}},
  "meshes": [{"procedural": {"type": "sphere", "radius": 0.4}, "transform": {"translate": [0, -0.5, 0]}}],
  "lights": [{"type": "directional", "direction": [0, -1, 0]}],
  "shadows": {"method": "rays", "step": 4}
})");
  const std::string command = "render " + scene + " --threads 1 --max-error 1/20 --error-includes shadows,image-plane " +
                              "--check --check-pixels 10 --pilot-dir " + path("pilot") + " --stats " +
                              path("stats.json") + " -o " + path("a.exr");
  const RunResult r = runMfrt(command);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("image plane chosen"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("shadows chosen"), std::string::npos) << r.output;
  std::ifstream in(path("stats.json"));
  const nlohmann::json m = nlohmann::json::parse(in).at("maxError");
  ASSERT_EQ(m.at("parts").size(), 3u) << m.dump();
  EXPECT_EQ(m["parts"][0]["part"], "rays");
  EXPECT_EQ(m["parts"][1]["part"], "shadows");
  EXPECT_EQ(m["parts"][2]["part"], "image plane");
  double sum = 0.0;
  for (const nlohmann::json& p : m["parts"]) sum += p.at("error").get<double>();
  EXPECT_NEAR(m.at("estimated").get<double>(), sum, 1e-12);
  EXPECT_TRUE(m.at("truth").contains("shadows")) << m.dump();
  EXPECT_TRUE(m.at("truth").contains("filter")) << m.dump();
  EXPECT_TRUE(m.at("settings").contains("shadows")) << m.dump();
  EXPECT_TRUE(m.at("settings").contains("filter")) << m.dump();
  EXPECT_LE(m.at("estimated").get<double>(), 1.0 / 20.0 / 1.25);
  // Ten pixels are too few to hold the frame's RMSE to E (ErrorBudget.* does, on whole
  // frames); the check ran against the truth of its own: converged shadows, N x N rays.
  EXPECT_EQ(m.at("check").at("pixels").get<int>(), 10);
  EXPECT_GT(m.at("check").at("rmse").get<double>(), 0.0);
}

}  // namespace
