// See pareto.h.
#include "tools/pareto.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/errors.h"
#include "core/output_file.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

namespace fs = std::filesystem;

namespace {

/// Bumped whenever paretoCandidates() changes, so older caches are not taken for this grid.
constexpr int kGridVersion = 1;

nlohmann::json fixedStep(double step) { return {{"integrator.step", step}, {"integrator.maxSubdivisionDepth", 0}}; }

/// A step rounded to 3 significant digits (the sqrt(2) ladder printed readably).
double readable(double v) {
  const double scale = std::pow(10.0, 2 - int(std::floor(std::log10(v))));
  return std::round(v * scale) / scale;
}

}  // namespace

double rowError(const StudyRow& row, ErrorNorm norm) {
  return norm == ErrorNorm::Rmse ? row.error.rmseRgba : row.error.maxRgba;
}

std::vector<nlohmann::json> paretoCandidates() {
  std::vector<nlohmann::json> out;
  // Fixed steps: 32 voxels down to 0.25 in ratios of sqrt(2) (error ~ step^2 for smooth media,
  // so neighbouring settings differ by about 2x in error and sqrt(2) in time).
  for (int k = 0; k <= 14; ++k) out.push_back(fixedStep(readable(32.0 * std::pow(0.5, 0.5 * k))));
  // The error-controlled rule (docs/compositing.md): base step, depth, tolerance and the
  // thin-feature guard varied together.
  for (double base : {16.0, 8.0, 4.0})
    for (int depth : {3, 5})
      for (double feature : {0.0, 3.0})
        for (double tolerance : {10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01})
          out.push_back({{"integrator.adaptive", "errorEstimate"},
                         {"integrator.step", base},
                         {"integrator.maxSubdivisionDepth", depth},
                         {"integrator.featureVoxels", feature},
                         {"integrator.errorTolerance", tolerance}});
  // The paper's rule (section 5), kept as its own family.
  for (double base : {4.0, 2.0})
    for (double threshold : {0.1, 0.03, 0.01, 0.003})
      out.push_back({{"integrator.adaptive", "transparencyDifference"},
                     {"integrator.step", base},
                     {"integrator.maxSubdivisionDepth", 3},
                     {"integrator.transparencyThreshold", threshold}});
  return out;
}

std::vector<std::size_t> paretoFront(const std::vector<StudyRow>& rows, ErrorNorm norm) {
  std::vector<std::size_t> order(rows.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // By time, ties by error: the faster of two equal errors dominates.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (rows[a].medianSeconds != rows[b].medianSeconds) return rows[a].medianSeconds < rows[b].medianSeconds;
    return rowError(rows[a], norm) < rowError(rows[b], norm);
  });
  std::vector<std::size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i : order) {
    const double e = rowError(rows[i], norm);
    if (e < best) {
      front.push_back(i);
      best = e;
    }
  }
  return front;
}

nlohmann::json settingsOfRow(const StudyRow& row) {
  nlohmann::json out = nlohmann::json::object();
  std::stringstream text(row.value);
  std::string item;
  while (std::getline(text, item, ';')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw SceneError("pareto: row value '" + row.value + "' is not k=v;k=v");
    out[item.substr(0, eq)] = parseSettingValue(item.substr(eq + 1));
  }
  return out;
}

std::string paretoKey(const StudySpec& spec) {
  SceneDocument document = SceneDocument::load(spec.scenePath);
  // As runStudy renders it: a scene without `filter` with one ray per pixel, so that a search
  // given that filter explicitly (--max-error's pilot) has the key of one that is not.
  if (!document.has("filter")) document.set("filter", nlohmann::json{{"samples", 1}});
  for (const auto& [key, value] : spec.settings) document.set(key, value);
  nlohmann::json j = document.json();
  j.erase("output");
  if (j.contains("integrator") && j["integrator"].is_object())
    for (const char* k : {"step", "maxSubdivisionDepth", "transparencyThreshold", "adaptive", "errorTolerance",
                          "featureVoxels"})
      j["integrator"].erase(k);
  std::ostringstream key;
  key << "grid " << kGridVersion << '|' << j.dump() << '|' << spec.referenceTolerance;
  if (spec.resolution) key << '|' << spec.resolution->x << 'x' << spec.resolution->y;
  return key.str();
}

IVec2 sceneResolution(const StudySpec& spec) {
  if (spec.resolution) return *spec.resolution;
  SceneDocument document = SceneDocument::load(spec.scenePath);
  for (const auto& [k, v] : spec.settings) document.set(k, v);
  const core::Camera camera = document.parseCamera();  // no volume is loaded for its size
  return IVec2(camera.width(), camera.height());
}

ParetoOutcome runPareto(const StudySpec& spec, const std::function<void(const std::string&)>& log) {
  if (!spec.series.empty()) throw SceneError("pareto: the search chooses the settings; give no series");
  if (spec.referenceSamples != 1) throw SceneError("pareto: the search measures along rays (reference samples 1)");
  const std::vector<nlohmann::json> candidates = paretoCandidates();
  const std::string key = paretoKey(spec);
  const fs::path dir(spec.outputDir);
  const fs::path cachePath = dir / "pareto.json";
  ParetoOutcome out;
  out.directory = dir.string();

  std::error_code ec;
  if (fs::exists(cachePath, ec)) {
    std::ifstream in(cachePath);
    nlohmann::json cache;
    try {
      in >> cache;
    } catch (const nlohmann::json::exception&) {
      cache = nullptr;  // unreadable: measured again below
    }
    if (cache.is_object() && cache.value("key", std::string()) == key && cache.contains("rows") &&
        cache["rows"].size() == candidates.size()) {
      for (const nlohmann::json& r : cache["rows"]) out.rows.push_back(studyRowFromJson(r));
      out.resolution = IVec2(cache["width"].get<int>(), cache["height"].get<int>());
      out.front = paretoFront(out.rows, ErrorNorm::Rmse);
      out.cached = true;
      log("pareto: " + std::to_string(out.rows.size()) + " settings measured before, read from " +
          cachePath.string());
      return out;
    }
  }

  StudySpec study = spec;
  study.series = {StudySeries{"", candidates}};
  fs::create_directories(dir);
  fs::remove(dir / "study.csv", ec);  // a fresh search: the CSV holds this grid's rows only
  const StudyOutcome measured = runStudyOutcome(study, log);
  out.rows = measured.rows;
  if (measured.cancelled || out.rows.size() != candidates.size()) {
    out.cancelled = true;
    return out;
  }
  out.front = paretoFront(out.rows, ErrorNorm::Rmse);
  out.resolution = sceneResolution(spec);

  nlohmann::json cache = {{"key", key}, {"width", out.resolution.x}, {"height", out.resolution.y},
                          {"threads", spec.threads}, {"repeat", spec.repeat}, {"rows", nlohmann::json::array()}};
  for (const StudyRow& r : out.rows) cache["rows"].push_back(studyRowToJson(r));
  core::writeFileSafely(cachePath.string(), cache.dump(1) + "\n", "pareto cache");

  std::ostringstream csv;
  csv.precision(9);
  csv << "settings,seconds_median,rmse_rgba,max_rgba,samples_per_ray,subdivisions_per_ray\n";
  for (std::size_t i : out.front) {
    const StudyRow& r = out.rows[i];
    csv << csvEscape(r.value) << ',' << r.medianSeconds << ',' << r.error.rmseRgba << ',' << r.error.maxRgba << ','
        << r.samplesPerRay << ',' << r.subdivisionsPerRay << "\n";
  }
  core::writeFileSafely((dir / "pareto.csv").string(), csv.str(), "Pareto front");
  return out;
}

}  // namespace mfrt::tools
