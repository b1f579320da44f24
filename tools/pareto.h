// The joint search of sampling settings (issue 20): `mfrt study SCENE --pareto` renders a grid
// of fixed steps, error-controlled and paper's-rule settings (several keys varied together,
// not one at a time), measures each against the continuum-limit reference as any study does
// (tools/study.h), and keeps the Pareto front of error against time. `mfrt render --max-error`
// runs the same search on a small pilot frame and picks from it (tools/error_target.h); both
// cache the measured rows in DIR/pareto.json, keyed by the scene's optics, so a second call
// costs nothing.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/math.h"
#include "tools/study.h"

namespace mfrt::tools {

/// Which error a front and a target are measured in: the RMSE over all pixels and the four
/// premultiplied RGBA channels, or the largest channel difference of any pixel.
enum class ErrorNorm { Rmse, Max };

/// `row`'s error in `norm`.
double rowError(const StudyRow& row, ErrorNorm norm);

/// The settings the search renders, each an object of dotted scene keys -> values (a joint
/// series, tools/study.h): fixed steps from 32 to 0.25 voxels in ratios of sqrt(2); the
/// error-controlled rule at base steps 4, 8, 16, depths 3 and 5, tolerances 10 to 0.01 and
/// featureVoxels 0 and 3; the paper's rule at base steps 2 and 4, depth 3, thresholds 0.1
/// to 0.003.
std::vector<nlohmann::json> paretoCandidates();

/// Indices of `rows` on the Pareto front of (median seconds, error in `norm`): sorted by time,
/// each with an error below every faster row's.
std::vector<std::size_t> paretoFront(const std::vector<StudyRow>& rows, ErrorNorm norm);

/// The candidate of a row of the search (its value "k1=v1;k2=v2" back as an object).
nlohmann::json settingsOfRow(const StudyRow& row);

struct ParetoOutcome {
  std::vector<StudyRow> rows;       ///< every candidate measured (order of paretoCandidates)
  std::vector<std::size_t> front;   ///< paretoFront(rows, Rmse)
  IVec2 resolution{0, 0};           ///< of the measured frames
  bool cached = false;              ///< read from pareto.json, nothing rendered
  bool cancelled = false;
  std::string directory;
};

/// The search's key for `spec`: the scene after the --set list, without the keys the search
/// sets and without `output`, its resolution and the reference tolerance.
std::string paretoKey(const StudySpec& spec);

/// The frame size the search renders: spec.resolution, else the scene's camera (after --set).
IVec2 sceneResolution(const StudySpec& spec);

/// Runs the search into spec.outputDir (spec.series empty: the search supplies the settings;
/// spec.referenceSamples 1: it measures along rays), or reads DIR/pareto.json when it holds
/// the same key (paretoKey) and every candidate. Writes study.csv (every row), pareto.csv (the
/// front) and pareto.json (the cache). `log` gets one line per measured row.
ParetoOutcome runPareto(const StudySpec& spec, const std::function<void(const std::string&)>& log);

}  // namespace mfrt::tools
