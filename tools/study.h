// Studies: what accuracy costs in time. A sweep renders a scene under several settings,
// times each (median of repeats) and compares it with the continuum-limit reference
// (eq. 18, rendered once per scene and cached), writing one CSV row per setting as it
// finishes so an interrupted study keeps what it measured.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image_metrics.h"
#include "core/math.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

/// One varied key with its values; every value is rendered once per repeat. A joint series
/// (`key` empty, `mfrt study --pareto`) varies several keys at once: each value is a JSON
/// object of dotted key -> value, applied together; its rows have key "settings" and the
/// value "k1=v1;k2=v2".
struct StudySeries {
  std::string key;                    ///< dotted scene key, e.g. "integrator.step"; empty: joint
  std::vector<nlohmann::json> values;
};

/// The CSV/log text of a series value ("4", "errorEstimate"; joint: "k1=v1;k2=v2").
std::string studyValueText(const StudySeries& series, const nlohmann::json& value);

/// A study spread over processes (`mpirun -np N mfrt study`, tools/mpi_render.h): run i (in
/// series order) is rendered whole by process i mod size, so its image, error columns and
/// counters are the ones one process gives and its timings are that process's. The hooks are
/// collective: every process calls them in the same order. Process 0 alone writes files and logs.
struct StudyProcesses {
  int rank = 0, size = 1;
  /// Renders `renderer` with `options` over all processes (the reference: image-parallel, the
  /// same bits as one process); the film on every process, the counters summed.
  std::function<RenderResult(const SceneRenderer& renderer, const RenderOptions& options)> renderShared;
  /// Process 0's `film` on every process (a cached reference); `film` is ignored elsewhere.
  std::function<core::Film(const core::Film& film)> shareFilm;
  /// Process 0's `flag` on every process.
  std::function<bool(bool flag)> shareFlag;
  /// Every process's `text`, in rank order, on process 0 (empty elsewhere).
  std::function<std::vector<std::string>(const std::string& text)> gather;
};

/// What to sweep and where to write.
struct StudySpec {
  std::string scenePath;
  std::vector<std::pair<std::string, nlohmann::json>> settings;  ///< applied to every run and the reference
  std::vector<StudySeries> series;
  int repeat = 3;
  std::optional<IVec2> resolution;
  int threads = 0;
  double referenceTolerance = 1e-5;  ///< of the reference integrator, on T and C per interval
  /// Image-plane sampling of the reference: N x N explicit rays per pixel with the scene's
  /// pixel filter (a tensor filter becomes its explicit Gaussian). 1 = one ray through each
  /// pixel centre, which isolates the error along rays; > 1 includes image-plane error.
  int referenceSamples = 1;
  std::string outputDir;
  /// Transient status ("[3/8] integrator.step=0.5, repeat 2/3: 40%"), possibly from worker
  /// threads (calls are serialised by runStudy); may be empty. Finished rows go to `log`.
  std::function<void(const std::string&)> status = {};
  /// Polled between renders and before each tile; once true, the study stops: the frame in
  /// flight is dropped (no row, no reference written), rows already written stay.
  std::function<bool()> cancel = {};
  /// Null: one process.
  std::optional<StudyProcesses> processes;
};

/// One measured setting.
struct StudyRow {
  std::string key, value;
  double medianSeconds = 0.0, minSeconds = 0.0, maxSeconds = 0.0;  ///< render phase only
  core::ImageError error;
  double samplesPerRay = 0.0, subdivisionsPerRay = 0.0;
  std::uint64_t depthCapHits = 0, sampleCapHits = 0, earlyTerminations = 0;
  double rmseRgbaSpread = 0.0;  ///< max - min of rmseRgba over the repeats (0: deterministic)
};

/// What runStudy did: the rows it wrote and whether it was cancelled before the end.
struct StudyOutcome {
  std::vector<StudyRow> rows;
  bool cancelled = false;
  std::string csvPath, referencePath;
};

/// Runs the study, appending rows to outputDir/study.csv (created with a header when new;
/// an existing file with another header is an error); `log` receives one line per finished
/// row. Each row is flushed as it is written. Throws mfrt errors on bad input.
std::vector<StudyRow> runStudy(const StudySpec& spec, const std::function<void(const std::string&)>& log);

/// As runStudy, also reporting cancellation and the paths written.
StudyOutcome runStudyOutcome(const StudySpec& spec, const std::function<void(const std::string&)>& log);

/// `s` as one CSV field: quoted (quotes doubled) when it holds a comma, quote or newline.
std::string csvEscape(const std::string& s);

/// A row as JSON (non-finite numbers as null) and back: the study's gather over MPI ranks,
/// and the cache of `mfrt study --pareto` (tools/pareto.h).
nlohmann::json studyRowToJson(const StudyRow& row);
StudyRow studyRowFromJson(const nlohmann::json& j);

/// The CSV header written by runStudy. Columns: scene, key, value (the varied setting),
/// repeat, seconds_* (render phase), rmse/max of premultiplied RGBA and of T against the
/// reference, psnr (dB, of rmse_rgba), samples and subdivisions per ray, cap hits, early
/// terminations, then rmse_rgba_spread (over repeats), settings (the --set list, "k=v;k=v"),
/// width, height, threads, reference (file name of the cached reference).
std::string studyCsvHeader();

}  // namespace mfrt::tools
