// The parts of E beyond the rays (tools/error_budget.h): --error-includes is parsed strictly;
// the combination of a ray setting and the parts' options follows its definition on hand-made
// rows; and on procedural scenes the chosen shadows and image-plane filter meet E on a full
// frame against the truth they are measured against (continuum along rays, converged shadow
// rays, the pixel's area integral), with each part's error falling as its option refines.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>

#include "core/errors.h"
#include "core/image_metrics.h"
#include "scenes/mfrt.h"
#include "tools/error_budget.h"
#include "tools/error_target.h"
#include "tools/pareto.h"

namespace mfrt::tools {
namespace {

namespace fs = std::filesystem;

std::string defaultScene() { return std::string(MFRT_SOURCE_DIR) + "/scenes/default.json"; }

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mfrt-error-budget-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

StudyRow row(const std::string& value, double seconds, double rmse) {
  StudyRow r;
  r.key = "settings";
  r.value = value;
  r.medianSeconds = seconds;
  r.error.rmseRgba = rmse;
  r.error.maxRgba = 10.0 * rmse;
  return r;
}

BudgetOption option(const std::string& key, double value, double rmse, double seconds, double setup = 0.0) {
  BudgetOption o;
  o.settings = {{key, value}};
  o.text = key + "=" + std::to_string(value);
  o.rmse = rmse;
  o.max = 10.0 * rmse;
  o.seconds = seconds;
  o.setupSeconds = setup;
  return o;
}

TEST(ErrorIncludes, ParsesListsAndRefusesUnknownParts) {
  const ErrorScope both = parseErrorIncludes("shadows,image-plane");
  EXPECT_TRUE(both.shadows);
  EXPECT_TRUE(both.imagePlane);
  const ErrorScope shadows = parseErrorIncludes("shadows");
  EXPECT_TRUE(shadows.shadows);
  EXPECT_FALSE(shadows.imagePlane);
  const ErrorScope plane = parseErrorIncludes("image-plane");
  EXPECT_FALSE(plane.shadows);
  EXPECT_TRUE(plane.imagePlane);
  const ErrorScope none = parseErrorIncludes("none");
  EXPECT_FALSE(none.shadows || none.imagePlane);
  for (const char* bad : {"", "shadow", "image plane", "shadows,,image-plane", "all", "none,shadows"}) {
    try {
      parseErrorIncludes(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("--error-includes"), std::string::npos) << e.what();
    }
  }
}

TEST(ChooseWithBudget, TakesTheCheapestCombinationWhoseSummedErrorIsWithinTheMargin) {
  ParetoOutcome rays;
  rays.resolution = IVec2(80, 60);
  rays.rows = {row("integrator.step=4", 1.0, 0.002), row("integrator.step=2", 2.0, 0.001)};
  BudgetPart shadows;
  shadows.name = "shadows";
  shadows.options = {option("shadows.step", 3, 0.002, 1.0), option("shadows.step", 1, 0.0005, 1.5)};
  shadows.baseline = 0;
  shadows.reference = {{"shadows.step", 0.125}};
  // E / 1.25 = 0.0032: step 4 + shadow step 3 sums to 0.004 (out); step 4 + shadow step 1 to
  // 0.0025 at 1.0 x 1.5 = 1.5 s; step 2 + shadow step 3 to 0.003 at 2 s; step 2 + 1 at 3 s.
  const ErrorChoice choice = chooseWithBudget(rays, {shadows}, 0.004, ErrorNorm::Rmse, 1.0);
  EXPECT_EQ(choice.settings.value("integrator.step", 0), 4);
  EXPECT_EQ(choice.settings.value("shadows.step", 0), 1);
  EXPECT_DOUBLE_EQ(choice.estimatedError, 0.0025);
  EXPECT_DOUBLE_EQ(choice.predictedSeconds, 1.5);
  EXPECT_EQ(choice.meeting, 3u);
  EXPECT_EQ(choice.searched, 4u);
  ASSERT_EQ(choice.parts.size(), 2u);
  EXPECT_EQ(choice.parts[0].name, "rays");
  EXPECT_DOUBLE_EQ(choice.parts[1].error, 0.0005);
  EXPECT_EQ(choice.truth.value("shadows.step", 0.0), 0.125);

  // The frame's scale multiplies the ray time, a setup cost does not: a shadow grid that costs
  // 5 s to build loses at a small frame and wins at a large one.
  BudgetPart grid = shadows;
  grid.options.push_back(option("shadows.fieldResolution", 128, 0.0005, 0.2, 5.0));
  EXPECT_EQ(chooseWithBudget(rays, {grid}, 0.004, ErrorNorm::Rmse, 1.0).settings.count("shadows.fieldResolution"), 0u);
  const ErrorChoice large = chooseWithBudget(rays, {grid}, 0.004, ErrorNorm::Rmse, 100.0);
  EXPECT_EQ(large.settings.value("shadows.fieldResolution", 0), 128);
  EXPECT_DOUBLE_EQ(large.predictedSeconds, 1.0 * 100.0 * 0.2 + 5.0);

  // The reference's own error (its last change) is added to every option of its part.
  BudgetPart unsure = shadows;
  unsure.referenceChange = 0.0008;
  const ErrorChoice careful = chooseWithBudget(rays, {unsure}, 0.004, ErrorNorm::Rmse, 1.0);
  EXPECT_EQ(careful.settings.value("integrator.step", 0), 2);  // 0.002 + 0.0005 + 0.0008 = 0.0033: out
  EXPECT_DOUBLE_EQ(careful.estimatedError, 0.001 + 0.0005 + 0.0008);

  // Nothing within E: refused, naming the least summed error.
  try {
    chooseWithBudget(rays, {shadows}, 0.001, ErrorNorm::Rmse, 1.0);
    ADD_FAILURE() << "accepted an unreachable E";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("0.0015"), std::string::npos) << e.what();
  }
  // Without parts it is chooseSettings.
  const ErrorChoice plain = chooseWithBudget(rays, {}, 0.004, ErrorNorm::Rmse, 1.0);
  EXPECT_EQ(plain.settings.value("integrator.step", 0), 4);
  EXPECT_TRUE(plain.parts.empty());
}

/// A ray pilot of four fixed steps (runPareto's search is tested in error_target_test.cpp;
/// these few keep the lit scene's test short).
ParetoOutcome rayPilot(const StudySpec& pilot) {
  StudySpec spec = pilot;
  spec.series = {StudySeries{"", {}}};
  for (double step : {4.0, 2.0, 1.0, 0.5})
    spec.series[0].values.push_back({{"integrator.step", step}, {"integrator.maxSubdivisionDepth", 0}});
  ParetoOutcome out;
  out.rows = runStudy(spec, [](const std::string&) {});
  out.front = paretoFront(out.rows, ErrorNorm::Rmse);
  out.resolution = *pilot.resolution;
  return out;
}

/// The truth of `document` with `truth` applied: the continuum along rays (tolerance 1e-4,
/// below E / 39 for every E tested), rendered once per truth.
class Truth {
 public:
  explicit Truth(SceneDocument document) : m_document(std::move(document)) {}

  /// The RMSE of `document` with `settings` against the truth with `truth` applied.
  double errorOf(const nlohmann::json& settings, const nlohmann::json& truth) {
    SceneDocument chosen = m_document;
    for (const auto& [k, v] : settings.items()) chosen.set(k, v);
    RenderOptions options;
    const RenderResult frame = SceneRenderer::fromDocument(chosen).render(options);
    if (!m_film || truth != m_truth) {
      SceneDocument reference = chosen;  // the chosen filter unless the truth sets its own
      for (const auto& [k, v] : truth.items()) reference.set(k, v);
      options.referenceTolerance = 1e-4;
      m_film = SceneRenderer::fromDocument(reference).render(options).film;
      m_truth = truth;
    }
    return core::compareFilms(frame.film, *m_film).rmseRgba;
  }

 private:
  SceneDocument m_document;
  std::optional<core::Film> m_film;
  nlohmann::json m_truth;
};

TEST(ErrorBudget, ChosenShadowsMeetTheTargetAgainstConvergedShadowRays) {
  // The default scene, denser, lit from above with shadow rays through the blobs onto the
  // torus and the blobs themselves at a coarse shadow step (8 voxels) whose error alone is
  // above E; coarse voxels keep the converged shadow rays affordable.
  const fs::path dir = freshDir("shadows");
  const std::vector<std::pair<std::string, nlohmann::json>> lit = {
      {"filter", nlohmann::json{{"samples", 1}}},
      {"volume.procedural.voxelSize", 0.05},
      {"volume.transferFunction.opacity", nlohmann::json::parse("[[0, 0], [0.1, 0], [0.5, 0.1], [1.2, 0.3]]")},
      {"volume.lighting", nlohmann::json{{"emissive", 0.3}, {"diffuse", 0.9}}},
      {"lights", nlohmann::json::array({{{"type", "directional"}, {"direction", {0.3, -1.0, -0.2}}}})},
      {"shadows", nlohmann::json{{"method", "rays"}, {"step", 8}}}};
  StudySpec pilot;
  pilot.scenePath = defaultScene();
  pilot.settings = lit;
  pilot.resolution = IVec2(16, 12);
  pilot.threads = 0;
  pilot.repeat = 1;
  pilot.outputDir = dir.string();
  const double target = 1.0 / 255.0;
  const ParetoOutcome rays = rayPilot(pilot);
  const std::optional<BudgetPart> shadows = measureShadowPart(pilot, target / 20.0, ErrorNorm::Rmse, {});
  ASSERT_TRUE(shadows);
  EXPECT_FALSE(shadows->cached);
  // The reference converged, and shadow rays' error falls with their step: 8, 4, 2, 1, 0.5, 0.25
  // voxels are options 1 to 6 (0 is the scene's own); the scene's own is above E.
  EXPECT_LT(shadows->referenceChange, target / 20.0);
  EXPECT_LE(shadows->reference["shadows"]["step"].get<double>(), 0.125);
  ASSERT_GE(shadows->options.size(), 7u);
  EXPECT_GT(shadows->options[0].rmse, target);
  for (std::size_t i = 1; i < 6; ++i)
    EXPECT_LT(shadows->options[i + 1].rmse, shadows->options[i].rmse) << shadows->options[i + 1].text;
  EXPECT_LT(shadows->options[6].rmse, 0.1 * shadows->options[1].rmse);
  EXPECT_TRUE(measureShadowPart(pilot, target / 20.0, ErrorNorm::Rmse, {})->cached);

  // The 32x24 frame with the choice, against continuum primary rays with converged shadows.
  SceneDocument document = SceneDocument::load(defaultScene());
  for (const auto& [k, v] : lit) document.set(k, v);
  document.set("camera.resolution", nlohmann::json::array({32, 24}));
  Truth truth(document);
  for (const double e : {1.0 / 100.0, target}) {
    const ErrorChoice choice = chooseWithBudget(rays, {*shadows}, e, ErrorNorm::Rmse, 4.0);
    ASSERT_TRUE(choice.truth.contains("shadows"));
    // Where the scene's own shadows alone exceed E they cannot be chosen; where they do not
    // (E = 1/100) they may be, when the machine's timings make them the cheapest.
    if (shadows->options[0].rmse > e) {
      EXPECT_NE(choice.settings["shadows"], shadows->options[0].settings["shadows"]) << choice.why;
    }
    const double rmse = truth.errorOf(choice.settings, choice.truth);
    EXPECT_LE(rmse, e) << choice.why;
    EXPECT_GT(rmse, 0.0);
  }
  // Shadows the scene does not have are not a part.
  StudySpec unlit = pilot;
  unlit.settings = {{"filter", nlohmann::json{{"samples", 1}}}};
  EXPECT_FALSE(measureShadowPart(unlit, target / 20.0, ErrorNorm::Rmse, {}));
  fs::remove_all(dir);
}

TEST(ErrorBudget, ChosenFilterMeetsTheTargetAgainstThePixelAreaIntegral) {
  // The default scene's torus edges alias at one ray per pixel; the truth is the box-filtered
  // pixel area of the continuum.
  const fs::path dir = freshDir("image-plane");
  const std::vector<std::pair<std::string, nlohmann::json>> coarse = {{"volume.procedural.voxelSize", 0.05}};
  StudySpec pilot;
  pilot.scenePath = defaultScene();
  pilot.settings = coarse;
  pilot.settings.emplace_back("filter", nlohmann::json{{"samples", 1}});
  pilot.resolution = IVec2(16, 12);
  pilot.threads = 0;
  pilot.repeat = 1;
  pilot.outputDir = dir.string();
  const IVec2 frame(32, 24);
  const double target = 1.0 / 100.0;
  const ParetoOutcome rays = rayPilot(pilot);
  const BudgetPart plane = measureImagePlanePart(pilot, frame, target / 20.0, ErrorNorm::Rmse, {}, 600, 2);
  EXPECT_EQ(plane.pixels, 600u);
  EXPECT_EQ(plane.reference["filter"]["type"], "box");
  // One ray per pixel (option 0) aliases; every pixel at 2x2, 3x3, 4x4 (options 1, 5, 9) less.
  ASSERT_GE(plane.options.size(), 21u);
  EXPECT_GT(plane.options[0].rmse, 2.0 * plane.options[9].rmse);
  EXPECT_GT(plane.options[1].rmse, plane.options[9].rmse);
  EXPECT_GT(plane.options[0].rmse, plane.options[1].rmse);

  SceneDocument document = SceneDocument::load(defaultScene());
  for (const auto& [k, v] : coarse) document.set(k, v);
  document.set("camera.resolution", nlohmann::json::array({frame.x, frame.y}));
  Truth truth(document);
  for (const double e : {target, 1.0 / 50.0}) {
    const ErrorChoice choice = chooseWithBudget(rays, {plane}, e, ErrorNorm::Rmse, 4.0);
    ASSERT_TRUE(choice.truth.contains("filter"));
    ASSERT_TRUE(choice.settings.contains("filter"));
    const double rmse = truth.errorOf(choice.settings, choice.truth);
    EXPECT_LE(rmse, e) << choice.why;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mfrt::tools
