// The `mfrt` command line: a thin main() over the scenes library. Only here are errors
// caught and turned into messages and exit codes (STYLE.md: library code never exits).
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <fstream>
#include <mutex>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/errors.h"
#include "core/image_io.h"
#include "core/image_writer.h"
#include "core/memory_budget.h"
#include "core/output_file.h"
#include "scenes/mfrt.h"
#include "tools/convert_command.h"
#include "tools/error_budget.h"
#include "tools/error_target.h"
#include "tools/info_command.h"
#include "tools/progress.h"
#include "tools/bench_command.h"
#include "tools/resolution_option.h"
#include "tools/study_command.h"
#include "volume/volume.h"
#ifdef MFRT_HAVE_MPI
#include "tools/mpi_render.h"  // mpirun -np N mfrt render (no MPI types in it)
#endif

namespace {

using namespace mfrt;
using Clock = std::chrono::steady_clock;

struct RenderArgs {
  std::string scene;
  std::string output;
  int threads = 0;
  std::string resolution;
  bool quiet = false;
  std::string statsPath;
  std::vector<std::string> settings;  ///< --set KEY=VALUE
  std::string maxMemory;              ///< --max-memory SIZE
  long long spp = 0;                  ///< --spp N (0: the scene's filter)
  std::string distribute = "image";   ///< --distribute (under mpirun): image or data
  std::string maxError;               ///< --max-error E (empty: the scene's own settings)
  std::string errorNorm = "rmse";     ///< --error-norm rmse|max
  std::string errorIncludes;          ///< --error-includes (empty: shadows)
  std::string pilotDir;               ///< --pilot-dir DIR (empty: the user's cache)
  bool check = false;                 ///< --check: measure the true error on random pixels
  long long checkPixels = 1000;       ///< --check-pixels N
};

/// --max-error: what was chosen, for the summary, --stats and the image's metadata.
struct ErrorTargetReport {
  double maxError = 0.0;
  tools::ErrorNorm norm = tools::ErrorNorm::Rmse;
  tools::ErrorChoice choice;
  double pilotSeconds = 0.0;
  std::string pilotDir;
};

/// "KEY=VALUE" texts of the chosen settings, as --set takes them.
std::vector<std::string> settingTexts(const nlohmann::json& settings) {
  std::vector<std::string> out;
  for (const auto& [key, value] : settings.items())
    out.push_back(key + "=" + (value.is_string() ? value.get<std::string>() : value.dump()));
  return out;
}

/// --max-error E: the pilot search (cached) at reduced resolution and the cheapest setting in
/// it that meets E (tools/error_target.h). Appends the chosen settings to `settings`.
ErrorTargetReport chooseForMaxError(const RenderArgs& args, std::vector<std::string>& settings) {
  ErrorTargetReport report;
  report.maxError = tools::parseMaxError(args.maxError);
  report.norm = tools::parseErrorNorm(args.errorNorm);
  const tools::ErrorScope scope = tools::parseErrorIncludes(args.errorIncludes.empty() ? "shadows" : args.errorIncludes);
  if (args.spp > 0)
    throw UnsupportedError("--max-error with --spp: E is measured along the pixels' own rays against their "
                           "continuum limit; set the image-plane sampling in the scene's `filter` instead");
  tools::StudySpec pilot;
  pilot.scenePath = args.scene;
  for (const std::string& s : args.settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw SceneError("--set '" + s + "': expected KEY=VALUE");
    pilot.settings.emplace_back(s.substr(0, eq), parseSettingValue(s.substr(eq + 1)));
  }
  // E is along one ray per pixel unless the scene file sets its own filter (as in studies):
  // the render below takes the same image-plane sampling as the pilot.
  const SceneDocument document = SceneDocument::load(args.scene);
  const bool ownFilter = document.has("filter");
  // With the image plane in E the rays are searched at one ray per pixel and the filter is a
  // part of its own (tools/error_budget.h).
  if (!ownFilter || scope.imagePlane) {
    pilot.settings.emplace_back("filter", nlohmann::json{{"samples", 1}});
    settings.push_back("filter={\"samples\": 1}");
  }
  IVec2 frame = args.resolution.empty() ? IVec2(0) : tools::parseResolutionOption(args.resolution);
  if (args.resolution.empty()) frame = tools::sceneResolution(pilot);
  pilot.resolution = tools::pilotResolution(frame);
  pilot.threads = args.threads;
  pilot.repeat = 3;
  // The reference must be well below E to measure it.
  pilot.referenceTolerance = tools::referenceToleranceFor(report.maxError);
  pilot.outputDir = args.pilotDir.empty() ? tools::defaultPilotDir(tools::paretoKey(pilot)) : args.pilotDir;
  report.pilotDir = pilot.outputDir;
  const bool tty = !args.quiet && ::isatty(STDERR_FILENO);
  if (tty)
    pilot.status = [](const std::string& text) {
      std::fprintf(stderr, "\rpilot %-72.72s", text.c_str());
      std::fflush(stderr);
    };
  const auto start = Clock::now();
  const tools::ParetoOutcome outcome = tools::runPareto(pilot, [](const std::string&) {});
  if (outcome.cancelled) throw Error("--max-error: the pilot search was interrupted");
  // The parts beyond the rays, each against its converged reference (tools/error_budget.h).
  std::vector<tools::BudgetPart> parts;
  const double partTolerance = report.maxError / 20.0;
  if (scope.shadows)
    if (auto part = tools::measureShadowPart(pilot, partTolerance, report.norm, pilot.status)) parts.push_back(*part);
  if (scope.imagePlane)
    parts.push_back(tools::measureImagePlanePart(pilot, frame, partTolerance, report.norm, pilot.status));
  if (tty) std::fprintf(stderr, "\r%80s\r", "");
  report.pilotSeconds = std::chrono::duration<double>(Clock::now() - start).count();
  bool partsCached = true;
  for (const tools::BudgetPart& p : parts) partsCached = partsCached && p.cached;
  const double frameScale = double(frame.x) * double(frame.y) /
                            (double(outcome.resolution.x) * double(outcome.resolution.y));
  report.choice = tools::chooseWithBudget(outcome, parts, report.maxError, report.norm, frameScale);
  for (const std::string& s : settingTexts(report.choice.settings)) settings.push_back(s);
  std::printf("max-error %.4g (%s): %s; pilot %s in %.1f s (%s)\n", report.maxError, args.errorNorm.c_str(),
              report.choice.why.c_str(), outcome.cached && partsCached ? "read from its cache" : "measured",
              report.pilotSeconds, report.pilotDir.c_str());
  // What E covers (docs/accuracy.md, "The shadows and the image plane").
  if (scope.imagePlane)
    std::printf("max-error: image plane chosen, against the pixel-area integral; ");
  else
    std::printf("max-error: image plane %s (not in E; --error-includes image-plane chooses it); ",
                ownFilter ? "as the scene's filter" : "one ray per pixel (the scene sets no filter)");
  if (!document.has("shadows"))
    std::printf("no shadows to choose\n");
  else if (scope.shadows)
    std::printf("shadows chosen, against converged shadow rays\n");
  else
    std::printf("shadows as the scene sets them, in the reference too: E excludes their discretization\n");
  return report;
}

/// This process's rank and the number of ranks (0 and 1 without MPI).
int mpiRank() {
#ifdef MFRT_HAVE_MPI
  return tools::mpi::rank();
#else
  return 0;
#endif
}
int mpiSize() {
#ifdef MFRT_HAVE_MPI
  return tools::mpi::size();
#else
  return 1;
#endif
}
bool mpiActive() {
#ifdef MFRT_HAVE_MPI
  return tools::mpi::active();
#else
  return false;
#endif
}

std::string humanCount(double n) {
  char buf[32];
  if (n >= 1e9) std::snprintf(buf, sizeof buf, "%.2f G", n / 1e9);
  else if (n >= 1e6) std::snprintf(buf, sizeof buf, "%.2f M", n / 1e6);
  else if (n >= 1e3) std::snprintf(buf, sizeof buf, "%.1f k", n / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", n);
  return buf;
}

/// Peak resident memory of this process so far, MiB (getrusage reports KiB on Linux).
double peakMemoryMiB() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

/// Writes the frame's work counters and phase timings as JSON (--stats).
void writeStats(const std::string& path, const SceneRenderer& renderer,
                const RenderResult& result, double loadSeconds, double writeSeconds,
                const nlohmann::json& distributed, const nlohmann::json& accuracy) {
  const Scene& scene = renderer.scene();
  nlohmann::json j = {
      {"scene", scene.sourcePath},
      {"resolution", {scene.camera.width(), scene.camera.height()}},
      {"effects", renderer.effects().names()},
      {"kernel", result.kernel},
      {"counts", statsToJson(result.stats)},  // every counter of core/render_stats.h
      {"peakMemoryMiB", peakMemoryMiB()},
      {"seconds",
       {{"load", loadSeconds}, {"build", result.buildSeconds}, {"render", result.renderSeconds},
        {"write", writeSeconds}}},
  };
  if (result.shadowSkipping) {
    // How the shadow rays found the occupied volume (shadows.skipping), and the figures "auto" used.
    const scenes::ShadowSkippingChoice& c = *result.shadowSkipping;
    j["shadowSkipping"] = {{"method", c.boxes ? "boxes" : "bounds"},
                           {"expectedSavedSamples", c.expectedSavedSamples},
                           {"queryCostSamples", scenes::kBoxQueryCostInSamples}};
  }
  // Under mpirun: the counts above are summed over the ranks; each rank's own figures here.
  if (!distributed.is_null()) j["distributed"] = distributed;
  if (!accuracy.is_null()) j["maxError"] = accuracy;  // --max-error: the choice and its estimate
  // Checked to the close (a full disk is an error, not lost statistics); atomic like images.
  core::writeFileSafely(path, j.dump(2) + "\n", "statistics");
}

int runRender(const RenderArgs& args) {
  const auto start = Clock::now();
  if (!args.maxMemory.empty()) core::setMemoryLimit(core::parseByteSize(args.maxMemory, "--max-memory"));
#ifdef MFRT_HAVE_MPI
  // Data-parallel: the bricks are planned from the files' topology first, so that each rank
  // loads only its brick and the ghost voxels (docs/distributed.md).
  std::optional<tools::mpi::DataPlan> plan;
  if (tools::mpi::active() && args.distribute == "data") plan = tools::mpi::planDataParallel(args.scene, args.settings);
#endif
  std::vector<std::string> settings = args.settings;
  std::optional<ErrorTargetReport> target;
  if (!args.maxError.empty()) {
    if (mpiActive()) throw UnsupportedError("--max-error under mpirun: run the pilot search as one process");
    // A bad -o fails now, not after the pilot search.
    if (!args.output.empty()) core::checkOutputPath(args.output);
    target = chooseForMaxError(args, settings);
  } else if (args.check) {
    throw SceneError("--check needs --max-error E (it measures the chosen settings' error)");
  } else if (!args.errorIncludes.empty()) {
    throw SceneError("--error-includes needs --max-error E (it says what E covers)");
  }
  Scene scene = loadScene(args.scene, settings, args.spp);
  // The image writer (OpenImageIO and its ~250 libraries, 0.5 s) loads while the frame renders:
  // loading it beside the scene held the scene load up for as long (a lock of the loader the
  // two share; docs/performance.md), the render keeps both cores busy either way.
  core::preloadImageIo();
#ifdef MFRT_HAVE_MPI
  if (plan) tools::mpi::checkGhostLayer(scene, *plan);
#endif
  if (!args.resolution.empty()) {
    const IVec2 r = tools::parseResolutionOption(args.resolution);
    scene.camera = scene.camera.withResolution(r.x, r.y);
    checkRenderMemory(scene);  // the load checked the scene's own resolution
  }
  const bool root = mpiRank() == 0;  // under mpirun only rank 0 writes and reports
  const std::string capWarning = sampleCapWarning(scene, args.threads);
  if (root && !capWarning.empty()) std::fprintf(stderr, "mfrt: warning: %s\n", capWarning.c_str());
  if (!args.output.empty()) scene.output.path = args.output;
  if (root) core::checkOutputPath(scene.output.path);  // fail before rendering, not after
  if (root) core::checkOutputIsNotAnInput(scene.output.path, {args.scene});
  if (root && !args.statsPath.empty()) {
    core::resolveOutputTarget(args.statsPath);
    core::checkOutputIsNotAnInput(args.statsPath, {args.scene, scene.output.path});
  }
  // NaN/Inf voxels were replaced by the background at load (docs/scene-format.md); say so.
  if (root && scene.volume)
    for (std::size_t i = 0; i < scene.volume->fields->fieldCount(); ++i) {
      const volume::FieldInfo& f = scene.volume->fields->field(i);
      if (f.nonFiniteValues > 0)
        std::fprintf(stderr, "mfrt: warning: field '%s' (%s): %llu NaN/Inf voxel values treated as background\n",
                     f.name.c_str(), f.source.c_str(), (unsigned long long)f.nonFiniteValues);
    }
  // The pilot search (--max-error) is reported on its own line, not as loading.
  const double loadSeconds =
      std::chrono::duration<double>(Clock::now() - start).count() - (target ? target->pilotSeconds : 0.0);

  const SceneRenderer renderer(std::move(scene));
  const Scene& rendered = renderer.scene();
  RenderOptions options;
  options.threads = args.threads;
  const bool showProgress = !args.quiet && !mpiActive() && ::isatty(STDERR_FILENO);
  std::mutex progressMutex;
  int lastPercent = -1;
  double lastShown = -1.0;
  const auto renderStart = Clock::now();
  // Percent, elapsed time and the time left (tools/progress.h): redrawn when the percent
  // changes or a second has passed.
  if (showProgress)
    options.progress = [&](double fraction) {
      const int percent = int(fraction * 100.0);
      const double elapsed = std::chrono::duration<double>(Clock::now() - renderStart).count();
      std::lock_guard<std::mutex> lock(progressMutex);
      if (percent != lastPercent || elapsed - lastShown >= 1.0) {
        lastPercent = percent;
        lastShown = elapsed;
        std::fprintf(stderr, "\r%-72s", tools::progressLine(fraction, elapsed).c_str());
        std::fflush(stderr);
      }
    };
  nlohmann::json distributed;  // null in one process
#ifdef MFRT_HAVE_MPI
  std::optional<tools::mpi::DistributedResult> d;
  if (tools::mpi::active()) {
    d = plan ? tools::mpi::renderDataParallel(renderer, options, *plan)
             : tools::mpi::renderImageParallel(renderer, options);
    if (!root) return 0;  // rank 0 alone writes the image and the statistics
    distributed = {{"mode", args.distribute}, {"ranks", tools::mpi::size()},
                   {"gatherSeconds", d->gatherSeconds}, {"perRank", nlohmann::json::array()}};
    if (plan) {
      distributed["activeVoxels"] = plan->totalWeight;  // the whole volume's, summed over fields
      distributed["ghostVoxels"] = plan->ghost;
    }
    for (const tools::mpi::RankFigures& f : d->ranks)
      distributed["perRank"].push_back({{"rank", f.rank},
                                        {"pixels", f.pixels},
                                        {"activeVoxels", f.activeVoxels},
                                        {"loadedActiveVoxels", f.loadedActiveVoxels},
                                        {"renderSeconds", f.renderSeconds},
                                        {"peakMemoryMiB", f.peakMemoryMiB},
                                        {"counts", statsToJson(f.stats)}});
  }
  const RenderResult result = d ? std::move(d->result) : renderer.render(options);
#else
  const RenderResult result = renderer.render(options);
#endif
  if (showProgress) std::fprintf(stderr, "\r%72s\r", "");

  const auto writeStart = Clock::now();
  core::ImageMetadata meta = renderMetadata(rendered, result);
  if (target) {
    meta.emplace_back("mfrt:maxError", float(target->maxError));
    meta.emplace_back("mfrt:errorNorm", args.errorNorm);
    meta.emplace_back("mfrt:estimatedError", float(target->choice.estimatedError));
  }
  core::writeImage(result.film, rendered.output.path, rendered.background, meta, rendered.output.displayAlpha());
  const double writeSeconds = std::chrono::duration<double>(Clock::now() - writeStart).count();
  const double total = std::chrono::duration<double>(Clock::now() - start).count();
  const double rays = double(result.stats.rays);
  // --max-error: the estimate, and with --check the error measured on random pixels.
  nlohmann::json accuracy;
  std::optional<tools::ErrorCheck> check;
  if (target) {
    if (args.check) {
      // The truth beyond the rays' continuum (converged shadows, the pixel-area filter) is a
      // renderer of its own; without it, the frame's renderer integrates the reference.
      std::optional<SceneRenderer> truth;
      if (!target->choice.truth.empty()) {
        std::vector<std::string> truthSettings = settings;
        for (const std::string& s : settingTexts(target->choice.truth)) truthSettings.push_back(s);
        Scene truthScene = loadScene(args.scene, truthSettings, 0);
        truthScene.camera = truthScene.camera.withResolution(rendered.camera.width(), rendered.camera.height());
        truth.emplace(std::move(truthScene));
      }
      check = tools::checkAgainstReference(truth ? *truth : renderer, result.film, std::size_t(args.checkPixels),
                                           tools::checkToleranceFor(target->maxError), args.threads);
    }
    accuracy = {{"target", target->maxError},
                {"norm", args.errorNorm},
                {"settings", target->choice.settings},
                {"estimated", target->choice.estimatedError},
                {"includes", args.errorIncludes.empty() ? "shadows" : args.errorIncludes},
                {"pilot",
                 {{"resolution", {target->choice.pilotResolution.x, target->choice.pilotResolution.y}},
                  {"settingsSearched", target->choice.searched},
                  {"settingsMeetingTarget", target->choice.meeting},
                  {"cached", target->choice.cached},
                  {"seconds", target->pilotSeconds},
                  {"directory", target->pilotDir}}}};
    if (!target->choice.parts.empty()) {
      accuracy["parts"] = nlohmann::json::array();
      for (const auto& p : target->choice.parts)
        accuracy["parts"].push_back({{"part", p.name}, {"settings", p.settings}, {"error", p.error}});
      accuracy["truth"] = target->choice.truth;
      accuracy["predictedSeconds"] = target->choice.predictedSeconds;
    }
    if (check)
      accuracy["check"] = {{"pixels", check->pixels}, {"rmse", check->rmseRgba}, {"max", check->maxRgba},
                           {"seconds", check->seconds}};
  }
  if (!args.statsPath.empty())
    writeStats(args.statsPath, renderer, result, loadSeconds, writeSeconds, distributed, accuracy);
  std::printf(
      "%s: %dx%d in %.3f s (load %.3f, build %.3f, render %.3f, write %.3f): %s rays, %s samples "
      "(%.1f per ray), %s subdivisions%s -> %s\n",
      args.scene.c_str(), rendered.camera.width(), rendered.camera.height(), total, loadSeconds,
      result.buildSeconds, result.renderSeconds, writeSeconds, humanCount(rays).c_str(),
      humanCount(double(result.stats.samples)).c_str(),
      rays > 0 ? double(result.stats.samples) / rays : 0.0,
      humanCount(double(result.stats.subdivisions)).c_str(),
      mpiActive() ? (", " + std::to_string(mpiSize()) + " ranks (" + args.distribute + "-parallel)").c_str() : "",
      rendered.output.path.c_str());
  if (target) {
    std::string sum;
    for (const auto& p : target->choice.parts) {
      char term[96];
      std::snprintf(term, sizeof term, "%s%s %.3g", sum.empty() ? "; the sum of " : " + ", p.name.c_str(), p.error);
      sum += term;
    }
    std::printf("estimated error %.3g (%s, from the %dx%d pilot%s; E %.4g)\n", target->choice.estimatedError,
                args.errorNorm.c_str(), target->choice.pilotResolution.x, target->choice.pilotResolution.y,
                sum.c_str(), target->maxError);
    if (check) {
      const double measured = target->norm == tools::ErrorNorm::Rmse ? check->rmseRgba : check->maxRgba;
      std::printf("check: %zu random pixels against the continuum reference in %.2f s: rmse %.3g, max %.3g; "
                  "measured %s %.3g against estimated %.3g: %s E\n",
                  check->pixels, check->seconds, check->rmseRgba, check->maxRgba, args.errorNorm.c_str(), measured,
                  target->choice.estimatedError, measured <= target->maxError ? "within" : "ABOVE");
    }
  }
  // Far from the origin t + step == t: those rays were marched coarsely (bounded), not hung.
  if (result.stats.degenerateSteps > 0)
    std::fprintf(stderr,
                 "mfrt: warning: %llu rays had a step below the resolution of t (far origin or "
                 "invalid step); they were marched coarsely\n",
                 (unsigned long long)result.stats.degenerateSteps);
  return 0;
}

/// An error that ends the command: in one process a message and the exit code; under mpirun
/// the message names the rank and the whole job ends (MPI_Abort), so no rank hangs waiting.
int fail(const std::string& message, int code) {
#ifdef MFRT_HAVE_MPI
  if (tools::mpi::active()) tools::mpi::abortJob(message, code);
#endif
  std::fprintf(stderr, "mfrt: %s\n", message.c_str());
  return code;
}

/// The first positional argument: the subcommand's name.
std::string subcommandName(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] != '-') return argv[i];
  return {};
}

int runMain(int argc, char** argv) {
  CLI::App app{"mfrt: multi-field, multi-resolution volume ray tracer"};
  app.set_version_flag("--version", std::string("mfrt ") + mfrt::version());
  // --help shows each option's default (subcommands inherit this from the app; list
  // options set default_str("") so that no "=[]" is shown).
  app.option_defaults()->always_capture_default();
  app.require_subcommand(1);
  RenderArgs render;
  CLI::App* renderCmd = app.add_subcommand("render", "Render a scene file to an image");
  renderCmd->add_option("scene", render.scene, "Scene file (JSON, comments allowed)")->required();
  renderCmd->add_option("-o,--output", render.output,
                        "Output image (.exr: float premultiplied RGBA + T; .png: 8-bit over the "
                        "background); default: the scene's output.path");
  renderCmd->add_option("--threads", render.threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  renderCmd->add_option("--resolution", render.resolution, "Override the camera resolution, WxH");
  renderCmd->add_flag("-q,--quiet", render.quiet, "No progress indicator");
  renderCmd->add_option("--set", render.settings,
                        "KEY=VALUE: override a scene setting by dotted key, e.g. integrator.step=0.25 "
                        "(repeatable; validated like the file)")->default_str("");
  renderCmd->add_option("--spp", render.spp,
                        "N rays per pixel on every pixel (N = n x n: 1, 4, 9, 16, ...): filter.samples=n "
                        "without the neighbour rule; 0 = the scene's filter (default: 3 x 3 rays at edges)")
      ->check(CLI::Range(0, 4096));
  renderCmd->add_option("--max-memory", render.maxMemory,
                        "Refuse renders whose film, image and shadow fields need more than SIZE "
                        "(e.g. 8G; default: the memory available)");
  renderCmd->add_option("--stats", render.statsPath,
                        "Write work counters and phase timings to this JSON file");
  renderCmd->add_option("--distribute", render.distribute,
                        "Under mpirun: how the frame is spread over the ranks (image: every rank "
                        "renders a share of the rows; data: every rank marches one brick of a k-d tree "
                        "over the volume, rank 0 composites the (C, T) segments); ignored in one process")
      ->check(CLI::IsMember({"image", "data"}));
  renderCmd->add_option("--max-error", render.maxError,
                        "E: choose the step and adaptive settings (and, per --error-includes, the shadows and "
                        "the image-plane filter) that meet this error at the least time (premultiplied RGBA "
                        "against the continuum limit along the pixels' rays; 0.004 or 1/255), from a pilot "
                        "search at reduced resolution cached per scene; prints the choice and the frame's "
                        "estimated error (docs/accuracy.md)");
  renderCmd->add_option("--error-norm", render.errorNorm,
                        "What --max-error bounds: rmse (over all pixels and channels) or max (largest pixel error)")
      ->check(CLI::IsMember({"rmse", "max"}));
  renderCmd->add_option("--error-includes", render.errorIncludes,
                        "What --max-error covers besides the error along the rays, each then chosen as a part of "
                        "E: shadows (the shadow method and resolution, against converged shadow rays; the "
                        "default), image-plane (the filter, against the pixel's area integral under the scene's "
                        "kernel), both (shadows,image-plane) or none (docs/accuracy.md)");
  renderCmd->add_option("--pilot-dir", render.pilotDir,
                        "Folder of --max-error's pilot search and its reference (default: "
                        "$XDG_CACHE_HOME/mfrt/pilots/<scene key>, else ~/.cache/mfrt/pilots/...); "
                        "`mfrt study --pareto -o DIR` at the same resolution fills it");
  renderCmd->add_flag("--check", render.check,
                      "With --max-error: render the continuum reference on random pixels and print the "
                      "measured error beside the estimate");
  renderCmd->add_option("--check-pixels", render.checkPixels, "Pixels --check renders again")
      ->check(CLI::Range(1LL, 1LL << 30));
  mfrt::tools::registerStudyCommand(app);
  mfrt::tools::registerBenchCommand(app);
  mfrt::tools::registerConvertCommand(app);
  mfrt::tools::registerInfoCommand(app);
  // Subcommand callbacks (convert, info, ...) run inside parse(), so mfrt errors are
  // caught around it as well.
  // A render or conversion killed by SIGINT/SIGTERM/SIGHUP removes its temporary file.
  mfrt::core::installTempFileCleanup();
  try {
    const std::string sub = subcommandName(argc, argv);
    if (mpiSize() > 1 && !sub.empty() && sub != "render" && sub != "study")
      throw UnsupportedError("mfrt " + sub + " over " + std::to_string(mpiSize()) +
                             " MPI ranks: a per-process command (only `mfrt render` and `mfrt study` are "
                             "distributed); run it as one process");
    app.parse(argc, argv);
    int code = 0;
    if (*renderCmd) code = runRender(render);
    // The summary lines are output too: a failed write to stdout (> /dev/full) is an error.
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      std::fprintf(stderr, "mfrt: error: cannot write to standard output: %s\n", std::strerror(errno));
      return 1;
    }
    return code;
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const mfrt::Error& e) {
    return fail(std::string(mpiActive() ? "" : "error: ") + e.what(), 1);
  } catch (const std::exception& e) {  // std::bad_alloc (out of memory) included
    return fail(std::string("internal error: ") + e.what(), 2);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef MFRT_HAVE_MPI
  mfrt::tools::mpi::initIfLaunched(&argc, &argv);
#endif
  const int code = runMain(argc, argv);
#ifdef MFRT_HAVE_MPI
  if (mfrt::tools::mpi::active()) {
    // A rank that failed without an exception (a parse error: the others may be in a
    // collective) ends the job; otherwise every rank finalises.
    if (code != 0) mfrt::tools::mpi::abortJob("exit code " + std::to_string(code), code);
    mfrt::tools::mpi::finalize();
  }
#endif
  return code;
}
