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

namespace mfrt::scenes {

/// One varied key with its values; every value is rendered once per repeat.
struct StudySeries {
  std::string key;                    ///< dotted scene key, e.g. "integrator.step"
  std::vector<nlohmann::json> values;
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
  std::string outputDir;
};

/// One measured setting.
struct StudyRow {
  std::string key, value;
  double medianSeconds = 0.0, minSeconds = 0.0, maxSeconds = 0.0;  ///< render phase only
  core::ImageError error;
  double samplesPerRay = 0.0, subdivisionsPerRay = 0.0;
  std::uint64_t depthCapHits = 0, sampleCapHits = 0, earlyTerminations = 0;
};

/// Runs the study, appending rows to outputDir/study.csv (created with a header when new);
/// `log` receives progress lines. Throws mfrt errors on bad input.
std::vector<StudyRow> runStudy(const StudySpec& spec, const std::function<void(const std::string&)>& log);

/// The CSV header written by runStudy.
std::string studyCsvHeader();

}  // namespace mfrt::scenes
