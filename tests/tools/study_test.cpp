// A tiny study: two step settings on a small image; the CSV has the documented columns
// and the error against the reference falls as the step shrinks; the reference is cached;
// a cancelled study keeps whole rows and never writes a partial reference.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "tools/study.h"

namespace mfrt::tools {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}

std::vector<std::vector<std::string>> readCsv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) rows.push_back(splitCsvLine(line));
  return rows;
}

StudySpec tinySpec(const fs::path& dir) {
  StudySpec spec;
  spec.scenePath = std::string(MFRT_SOURCE_DIR) + "/scenes/default.json";
  spec.resolution = IVec2(16, 12);
  spec.repeat = 2;
  spec.threads = 1;
  spec.referenceTolerance = 1e-5;
  spec.outputDir = dir.string();
  spec.settings = {{"integrator.terminationTransparency", 0.0}};
  spec.series = {{"integrator.step", {2.0, 0.25}}};
  return spec;
}

int referenceFiles(const fs::path& dir) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    n += entry.path().filename().string().rfind("reference-", 0) == 0;
  return n;
}

TEST(Study, TinyStepSweepWritesCsvAndErrorFalls) {
  const fs::path dir = fs::temp_directory_path() / "mfrt-study-test";
  fs::remove_all(dir);
  const StudySpec spec = tinySpec(dir);
  std::vector<std::string> log;
  const std::vector<StudyRow> rows = runStudy(spec, [&](const std::string& l) { log.push_back(l); });
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_LT(rows[1].error.rmseRgba, rows[0].error.rmseRgba);
  EXPECT_GT(rows[0].error.rmseRgba, 0.0);
  EXPECT_GT(rows[1].samplesPerRay, rows[0].samplesPerRay);
  // Renders are deterministic: both repeats give the same error.
  EXPECT_EQ(rows[0].rmseRgbaSpread, 0.0);

  const auto csv = readCsv(dir / "study.csv");
  ASSERT_EQ(csv.size(), 3u);  // header + 2 rows
  const std::vector<std::string> expected = {
      "scene", "key", "value", "repeat", "seconds_median", "seconds_min", "seconds_max", "rmse_rgba",
      "max_rgba", "rmse_t", "max_t", "psnr", "samples_per_ray", "subdivisions_per_ray", "depth_cap_hits",
      "sample_cap_hits", "early_terminations", "rmse_rgba_spread", "settings", "width", "height", "threads",
      "reference"};
  EXPECT_EQ(csv[0], expected);
  const auto column = [&](const std::string& name) {
    return std::size_t(std::find(expected.begin(), expected.end(), name) - expected.begin());
  };
  for (std::size_t r = 1; r < csv.size(); ++r) {
    ASSERT_EQ(csv[r].size(), expected.size()) << "row " << r;
    EXPECT_EQ(csv[r][column("key")], "integrator.step");
    EXPECT_EQ(csv[r][column("settings")], "integrator.terminationTransparency=0.0");
    EXPECT_EQ(csv[r][column("width")], "16");
    EXPECT_EQ(csv[r][column("height")], "12");
    EXPECT_TRUE(fs::exists(dir / csv[r][column("reference")]));
    EXPECT_GE(std::stod(csv[r][column("seconds_max")]), std::stod(csv[r][column("seconds_min")]));
  }
  EXPECT_EQ(csv[1][column("value")], "2.0");
  EXPECT_EQ(csv[2][column("value")], "0.25");
  EXPECT_LT(std::stod(csv[2][column("rmse_rgba")]), std::stod(csv[1][column("rmse_rgba")]));
  EXPECT_GT(std::stod(csv[2][column("psnr")]), std::stod(csv[1][column("psnr")]));

  // Second run reuses the cached reference, appends, and gives the same errors.
  log.clear();
  const std::vector<StudyRow> again = runStudy(spec, [&](const std::string& l) { log.push_back(l); });
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[0].error.rmseRgba, rows[0].error.rmseRgba);
  EXPECT_EQ(again[1].error.rmseT, rows[1].error.rmseT);
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.front().find("cached"), std::string::npos);
  EXPECT_EQ(readCsv(dir / "study.csv").size(), 5u);
  EXPECT_EQ(referenceFiles(dir), 1);
  fs::remove_all(dir);
}

TEST(Study, CancelKeepsFinishedRowsAndWritesNoPartialReference) {
  const fs::path dir = fs::temp_directory_path() / "mfrt-study-cancel-test";
  fs::remove_all(dir);
  StudySpec spec = tinySpec(dir);
  spec.repeat = 1;
  // Cancelled during the reference: nothing is written.
  spec.cancel = [] { return true; };
  StudyOutcome outcome = runStudyOutcome(spec, [](const std::string&) {});
  EXPECT_TRUE(outcome.cancelled);
  EXPECT_TRUE(outcome.rows.empty());
  EXPECT_EQ(referenceFiles(dir), 0);
  EXPECT_FALSE(fs::exists(dir / "study.csv"));

  // Cancelled after the first row: that row is in the CSV, whole.
  int rowsLogged = 0;  // row lines start with "[i/n]"
  spec.cancel = [&] { return rowsLogged >= 1; };
  outcome = runStudyOutcome(spec, [&](const std::string& l) { rowsLogged += !l.empty() && l[0] == '['; });
  EXPECT_TRUE(outcome.cancelled);
  ASSERT_EQ(outcome.rows.size(), 1u);
  EXPECT_EQ(referenceFiles(dir), 1);
  const auto csv = readCsv(dir / "study.csv");
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(csv[1].size(), csv[0].size());

  // A CSV with other columns is refused before any rendering.
  std::ofstream(dir / "study.csv") << "scene,key,value\n";
  EXPECT_THROW(runStudy(tinySpec(dir), [](const std::string&) {}), std::exception);
  fs::remove_all(dir);
}

// A typo in a varied key, or a bad value, fails before the reference is rendered.
TEST(Study, VariedKeysAndValuesAreValidatedBeforeTheReference) {
  const fs::path dir = fs::temp_directory_path() / "mfrt-study-validate";
  fs::remove_all(dir);
  for (const StudySeries& series : {StudySeries{"integrator.stpe", {1.0}},
                                    StudySeries{"integrator.step", {1.0, -1.0}}}) {
    StudySpec spec = tinySpec(dir);
    spec.series = {series};
    std::vector<std::string> log;
    try {
      runStudy(spec, [&](const std::string& l) { log.push_back(l); });
      ADD_FAILURE() << series.key << ": no error";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("/" + std::string(series.key == "integrator.stpe" ? "integrator/stpe"
                                                                                               : "integrator/step")),
                std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(log.empty()) << log.front();  // no "reference: ..." line
    EXPECT_TRUE(!fs::exists(dir) || referenceFiles(dir) == 0);
  }
  fs::remove_all(dir);
}

TEST(Study, FineImagePlaneReferenceIncludesImagePlaneError) {
  const fs::path dir = fs::temp_directory_path() / "mfrt-study-refsamples";
  fs::remove_all(dir);
  StudySpec spec = tinySpec(dir);
  spec.repeat = 1;
  const std::vector<StudyRow> centres = runStudy(spec, [](const std::string&) {});
  spec.referenceSamples = 4;  // 4 x 4 rays per pixel: the one-ray settings now alias against it
  const std::vector<StudyRow> fine = runStudy(spec, [](const std::string&) {});
  ASSERT_EQ(centres.size(), fine.size());
  EXPECT_GT(fine.back().error.rmseRgba, 3.0 * centres.back().error.rmseRgba);
  EXPECT_EQ(referenceFiles(dir), 2);  // cached separately
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfrt::tools
