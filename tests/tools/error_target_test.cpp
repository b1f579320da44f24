// Accuracy as an input (tools/error_target.h, tools/pareto.h): E is parsed strictly; the
// Pareto front and the choice follow their definitions on hand-made rows; a joint study
// (several keys per run, the loaded scene reused for sampling keys) measures exactly what a
// one-key study measures; and the settings chosen from a pilot meet E on a full frame of a
// procedural scene, against its continuum-limit reference (the integral to 1e-5).
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <string>

#include "core/errors.h"
#include "core/image_metrics.h"
#include "scenes/mfrt.h"
#include "tools/error_target.h"
#include "tools/pareto.h"
#include "tools/study.h"

namespace mfrt::tools {
namespace {
namespace fs = std::filesystem;

std::string defaultScene() { return std::string(MFRT_SOURCE_DIR) + "/scenes/default.json"; }

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mfrt-error-target-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

StudyRow row(const std::string& value, double seconds, double rmse, double max = 0.0) {
  StudyRow r;
  r.key = "settings";
  r.value = value;
  r.medianSeconds = seconds;
  r.error.rmseRgba = rmse;
  r.error.maxRgba = max > 0.0 ? max : 10.0 * rmse;
  return r;
}

TEST(MaxError, AcceptsNumbersAndFractions) {
  EXPECT_DOUBLE_EQ(parseMaxError("0.004"), 0.004);
  EXPECT_DOUBLE_EQ(parseMaxError("4e-3"), 0.004);
  EXPECT_DOUBLE_EQ(parseMaxError("1/255"), 1.0 / 255.0);
  EXPECT_DOUBLE_EQ(parseMaxError("2/1000"), 0.002);
}

TEST(MaxError, RefusesWhatBoundsNothing) {
  for (const char* bad : {"-0.1", "0", "0.0", "nan", "NaN", "inf", "-inf", "abc", "", "1/0", "0.5x", " 0.1", "1",
                          "2", "1/-255", "/255", "1/", "1e-9"}) {
    try {
      parseMaxError(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("--max-error '" + std::string(bad) + "'"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parseErrorNorm("mean"), SceneError);
  EXPECT_EQ(parseErrorNorm("max"), ErrorNorm::Max);
}

TEST(ParetoFront, KeepsRowsFasterOrMoreAccurateThanEveryOther) {
  const std::vector<StudyRow> rows = {row("a", 1.0, 0.010), row("b", 2.0, 0.020),  // b: slower and worse than a
                                      row("c", 3.0, 0.005), row("d", 0.5, 0.050),
                                      row("e", 3.0, 0.004),  // ties c's time with less error: c is dominated
                                      row("f", 9.0, 0.004)};
  const std::vector<std::size_t> front = paretoFront(rows, ErrorNorm::Rmse);
  ASSERT_EQ(front.size(), 3u);
  EXPECT_EQ(rows[front[0]].value, "d");
  EXPECT_EQ(rows[front[1]].value, "a");
  EXPECT_EQ(rows[front[2]].value, "e");
}

TEST(ChooseSettings, TakesTheFastestWithinTheMarginAndSaysWhenNoneIs) {
  ParetoOutcome pilot;
  pilot.rows = {row("integrator.step=8", 1.0, 0.0050), row("integrator.step=4", 2.0, 0.0030),
                row("integrator.step=2", 4.0, 0.0010), row("integrator.adaptive=errorEstimate;integrator.step=8", 1.5,
                                                           0.0031)};
  pilot.front = paretoFront(pilot.rows, ErrorNorm::Rmse);
  pilot.resolution = IVec2(80, 60);
  // E = 0.004: accepted below 0.004 / 1.25 = 0.0032; step 8 (0.005) is not, the adaptive row is.
  const ErrorChoice c = chooseSettings(pilot, 0.004, ErrorNorm::Rmse);
  EXPECT_EQ(c.pilot.value, "integrator.adaptive=errorEstimate;integrator.step=8");
  EXPECT_EQ(c.settings["integrator.adaptive"], "errorEstimate");
  EXPECT_EQ(c.settings["integrator.step"], 8);
  EXPECT_EQ(c.meeting, 3u);
  EXPECT_DOUBLE_EQ(c.estimatedError, 0.0031);
  EXPECT_NE(c.why.find("integrator.step=8, gives 0.005"), std::string::npos) << c.why;
  // The max norm takes the max column with its own margin.
  const ErrorChoice m = chooseSettings(pilot, 0.08, ErrorNorm::Max);
  EXPECT_EQ(m.pilot.value, "integrator.adaptive=errorEstimate;integrator.step=8");  // 0.031 <= 0.08 / 2
  try {
    chooseSettings(pilot, 0.0005, ErrorNorm::Rmse);
    ADD_FAILURE() << "no setting reaches 0.0005";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator.step=2, gives 0.001"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ask for at least"), std::string::npos) << e.what();
  }
}

TEST(PilotResolution, KeepsAboutTheRayBudgetAndTheAspect) {
  EXPECT_EQ(pilotResolution(IVec2(320, 240)), IVec2(80, 60));
  EXPECT_EQ(pilotResolution(IVec2(640, 480)), IVec2(80, 60));
  EXPECT_EQ(pilotResolution(IVec2(60, 40)), IVec2(60, 40));     // already small: the frame itself
  EXPECT_EQ(pilotResolution(IVec2(4000, 10)), IVec2(1386, 10)); // a side never below 16 or the frame's
}

TEST(JointStudy, MeasuresWhatOneKeyStudiesMeasure) {
  // The joint series reuses the loaded scene with each run's integrator settings; the
  // one-key series loads each run's scene whole. Same films, so the same errors to the bit.
  const fs::path joint = freshDir("joint"), single = freshDir("single");
  StudySpec spec;
  spec.scenePath = defaultScene();
  spec.resolution = IVec2(16, 12);
  spec.repeat = 1;
  spec.threads = 1;
  spec.outputDir = joint.string();
  spec.series = {{"", {nlohmann::json{{"integrator.step", 2.0}, {"integrator.maxSubdivisionDepth", 0}},
                       nlohmann::json{{"integrator.adaptive", "errorEstimate"}, {"integrator.step", 4.0},
                                      {"integrator.maxSubdivisionDepth", 3}, {"integrator.errorTolerance", 0.1}}}}};
  const std::vector<StudyRow> a = runStudy(spec, [](const std::string&) {});
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].key, "settings");
  EXPECT_EQ(a[0].value, "integrator.maxSubdivisionDepth=0;integrator.step=2.0");
  EXPECT_EQ(settingsOfRow(a[1])["integrator.adaptive"], "errorEstimate");
  EXPECT_GT(a[1].subdivisionsPerRay, 0.0);

  spec.outputDir = single.string();
  spec.settings = {{"integrator.adaptive", "errorEstimate"}, {"integrator.maxSubdivisionDepth", 3},
                   {"integrator.errorTolerance", 0.1}};
  spec.series = {{"integrator.step", {4.0}}};
  const std::vector<StudyRow> b = runStudy(spec, [](const std::string&) {});
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[1].error.rmseRgba, b[0].error.rmseRgba);
  EXPECT_EQ(a[1].samplesPerRay, b[0].samplesPerRay);
  // A bad value in a joint run fails at its JSON pointer before the reference.
  spec.outputDir = joint.string();
  spec.settings.clear();
  spec.series = {{"", {nlohmann::json{{"integrator.step", -1.0}}}}};
  EXPECT_THROW(runStudy(spec, [](const std::string&) {}), SceneError);
  fs::remove_all(joint);
  fs::remove_all(single);
}

TEST(MaxErrorChoice, MeetsTheTargetOnAFullFrameAndCachesThePilot) {
  // The pilot at 24x18 chooses; the 64x48 frame rendered with the choice is compared with
  // its own continuum-limit reference.
  const fs::path dir = freshDir("pilot");
  StudySpec pilot;
  pilot.scenePath = defaultScene();
  pilot.settings = {{"filter", nlohmann::json{{"samples", 1}}}};
  pilot.resolution = IVec2(24, 18);
  pilot.threads = 1;
  pilot.repeat = 1;
  pilot.outputDir = dir.string();
  const ParetoOutcome measured = runPareto(pilot, [](const std::string&) {});
  ASSERT_EQ(measured.rows.size(), paretoCandidates().size());
  EXPECT_FALSE(measured.cached);
  EXPECT_TRUE(fs::exists(dir / "pareto.csv"));
  // `mfrt study --pareto` gives no filter setting (the study adds one ray per pixel itself):
  // the same search, so the same cache.
  StudySpec study = pilot;
  study.settings.clear();
  const ParetoOutcome again = runPareto(study, [](const std::string&) {});
  EXPECT_TRUE(again.cached);
  ASSERT_EQ(again.rows.size(), measured.rows.size());
  EXPECT_EQ(again.rows[5].error.rmseRgba, measured.rows[5].error.rmseRgba);

  for (const double target : {1.0 / 100.0, 1.0 / 255.0, 1.0 / 1000.0}) {
    const ErrorChoice choice = chooseSettings(measured, target, ErrorNorm::Rmse);
    SceneDocument document = SceneDocument::load(defaultScene());
    document.set("filter", nlohmann::json{{"samples", 1}});
    document.set("camera.resolution", nlohmann::json::array({64, 48}));
    SceneDocument chosen = document;
    for (const auto& [k, v] : choice.settings.items()) chosen.set(k, v);
    RenderOptions options;
    options.threads = 1;
    const RenderResult frame = SceneRenderer::fromDocument(chosen).render(options);
    options.referenceTolerance = 1e-5;
    const RenderResult reference = SceneRenderer::fromDocument(document).render(options);
    const double rmse = core::compareFilms(frame.film, reference.film).rmseRgba;
    EXPECT_LE(rmse, target) << "E " << target << ": " << choice.why;
    EXPECT_GT(rmse, 0.0);
    // And --check's estimate of that error, on 300 of the 3072 pixels, is within a factor 2 of it.
    const ErrorCheck check =
        checkAgainstReference(SceneRenderer::fromDocument(chosen), frame.film, 300, 1e-5, 1);
    EXPECT_EQ(check.pixels, 300u);
    EXPECT_GT(check.rmseRgba, 0.5 * rmse);
    EXPECT_LT(check.rmseRgba, 2.0 * rmse);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfrt::tools
