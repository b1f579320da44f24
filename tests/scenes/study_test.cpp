// A tiny study: two step settings on a small image; the CSV has the documented columns
// and the error against the reference falls as the step shrinks; the reference is cached.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scenes/study.h"

namespace mfrt::scenes {
namespace {
namespace fs = std::filesystem;

TEST(Study, TinyStepSweepWritesCsvAndErrorFalls) {
  const fs::path dir = fs::temp_directory_path() / "mfrt-study-test";
  fs::remove_all(dir);
  StudySpec spec;
  spec.scenePath = std::string(MFRT_SOURCE_DIR) + "/scenes/default.json";
  spec.resolution = IVec2(16, 12);
  spec.repeat = 1;
  spec.threads = 1;
  spec.referenceTolerance = 1e-5;
  spec.outputDir = dir.string();
  spec.settings = {{"integrator.terminationTransparency", 0.0}};
  spec.series = {{"integrator.step", {2.0, 0.25}}};
  std::vector<std::string> log;
  const std::vector<StudyRow> rows = runStudy(spec, [&](const std::string& l) { log.push_back(l); });
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_LT(rows[1].error.rmseRgba, rows[0].error.rmseRgba);
  EXPECT_GT(rows[1].samplesPerRay, rows[0].samplesPerRay);
  std::ifstream csv(dir / "study.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, studyCsvHeader());
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 2);
  // Second run reuses the cached reference and appends.
  runStudy(spec, [&](const std::string& l) { log.push_back(l); });
  EXPECT_NE(log.back().find("step"), std::string::npos);
  bool cached = false;
  for (const std::string& l : log) cached |= l.find("cached") != std::string::npos;
  EXPECT_TRUE(cached);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfrt::scenes
