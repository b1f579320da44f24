// See study.h. The reference film is cached as DIR/reference-<hash>.exr, keyed by the
// patched scene text, resolution and tolerance, so reruns and several invocations into
// one folder pay for it once.
#include "tools/study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "core/errors.h"
#include "core/image_writer.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

// A study drives the renderer through the public API (scenes/mfrt.h), as any embedding
// program would: scene documents patched by key, parsed, rendered by SceneRenderer.

namespace fs = std::filesystem;
namespace {

Scene sceneWith(const SceneDocument& document, const std::optional<IVec2>& resolution) {
  Scene scene = document.parse();
  if (resolution) scene.camera = scene.camera.withResolution(resolution->x, resolution->y);
  return scene;
}

core::Film filmFromImage(const core::ImageData& image, const std::string& path) {
  const auto channel = [&](const std::string& name) {
    const auto it = std::find(image.channels.begin(), image.channels.end(), name);
    if (it == image.channels.end()) throw IoError(path + ": cached reference lacks channel " + name);
    return int(it - image.channels.begin());
  };
  const int r = channel("R"), g = channel("G"), b = channel("B"), a = channel("A"), t = channel("T");
  const std::size_t nc = image.channels.size();
  core::Film film(image.width, image.height);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const float* p = &image.pixels[(std::size_t(y) * image.width + x) * nc];
      film.setPixel(x, y, Vec3(p[r], p[g], p[b]), p[a], p[t]);
    }
  return film;
}


/// A row as JSON for the gather over ranks (non-finite numbers as null: PSNR of identical films).
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
double number(const nlohmann::json& j) { return j.is_null() ? std::numeric_limits<double>::infinity() : j.get<double>(); }

}  // namespace

std::string csvEscape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

nlohmann::json studyRowToJson(const StudyRow& r) {
  return {{"key", r.key}, {"value", r.value}, {"median", number(r.medianSeconds)}, {"min", number(r.minSeconds)},
          {"max", number(r.maxSeconds)}, {"rmseRgba", number(r.error.rmseRgba)}, {"maxRgba", number(r.error.maxRgba)},
          {"rmseT", number(r.error.rmseT)}, {"maxT", number(r.error.maxT)}, {"psnr", number(r.error.psnr)},
          {"samplesPerRay", number(r.samplesPerRay)}, {"subdivisionsPerRay", number(r.subdivisionsPerRay)},
          {"depthCapHits", r.depthCapHits}, {"sampleCapHits", r.sampleCapHits},
          {"earlyTerminations", r.earlyTerminations}, {"rmseRgbaSpread", number(r.rmseRgbaSpread)}};
}

StudyRow studyRowFromJson(const nlohmann::json& j) {
  StudyRow r;
  r.key = j["key"].get<std::string>();
  r.value = j["value"].get<std::string>();
  r.medianSeconds = number(j["median"]);
  r.minSeconds = number(j["min"]);
  r.maxSeconds = number(j["max"]);
  r.error.rmseRgba = number(j["rmseRgba"]);
  r.error.maxRgba = number(j["maxRgba"]);
  r.error.rmseT = number(j["rmseT"]);
  r.error.maxT = number(j["maxT"]);
  r.error.psnr = number(j["psnr"]);
  r.samplesPerRay = number(j["samplesPerRay"]);
  r.subdivisionsPerRay = number(j["subdivisionsPerRay"]);
  r.depthCapHits = j["depthCapHits"].get<std::uint64_t>();
  r.sampleCapHits = j["sampleCapHits"].get<std::uint64_t>();
  r.earlyTerminations = j["earlyTerminations"].get<std::uint64_t>();
  r.rmseRgbaSpread = number(j["rmseRgbaSpread"]);
  return r;
}

namespace {

/// The integrator keys that change how rays are sampled, not what the scene is: the
/// reference ignores them, and a run that changes only these reuses the loaded scene.
constexpr const char* kSamplingKeys[] = {"step", "maxSubdivisionDepth", "transparencyThreshold", "maxSamplesPerRay",
                                         "adaptive", "errorTolerance", "featureVoxels", "terminationTransparency"};

bool isSamplingKey(const std::string& key) {
  const std::string prefix = "integrator.";
  if (key.compare(0, prefix.size(), prefix) != 0) return false;
  const std::string rest = key.substr(prefix.size());
  return std::any_of(std::begin(kSamplingKeys), std::end(kSamplingKeys), [&](const char* k) { return rest == k; });
}

/// Whether `value` of `series` changes sampling keys only.
bool samplingOnly(const StudySeries& series, const nlohmann::json& value) {
  if (!series.key.empty()) return isSamplingKey(series.key);
  if (!value.is_object()) return false;
  for (const auto& item : value.items())
    if (!isSamplingKey(item.key())) return false;
  return true;
}

/// The scenes of a study's runs. A run that changes sampling keys only copies the base scene
/// (its volumes, meshes and tables loaded once) with the run's integrator settings, read and
/// validated by the loader from the run's own JSON, so a sweep of many settings over a large
/// volume loads it once instead of twice per setting.
class RunScenes {
 public:
  RunScenes(const SceneDocument& base, const std::optional<IVec2>& resolution)
      : m_base(base), m_resolution(resolution) {}

  Scene scene(const SceneDocument& patched, bool sampling) {
    if (!sampling) return sceneWith(patched, m_resolution);
    if (!m_loaded) m_loaded = sceneWith(m_base, m_resolution);
    Scene scene = *m_loaded;
    scene.integrator = patched.parseIntegrator();
    return scene;
  }

 private:
  const SceneDocument& m_base;
  std::optional<IVec2> m_resolution;
  std::optional<Scene> m_loaded;
};

/// `value` of `series` applied to `document` (every key of a joint series' object).
void applySeriesValue(SceneDocument& document, const StudySeries& series, const nlohmann::json& value) {
  if (!series.key.empty()) return document.set(series.key, value);
  if (!value.is_object()) throw SceneError("study: a joint series' values must be objects of dotted keys");
  for (const auto& [key, v] : value.items()) document.set(key, v);
}

}  // namespace

std::string studyValueText(const StudySeries& series, const nlohmann::json& value) {
  const auto text = [](const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
  if (!series.key.empty()) return text(value);
  std::string out;
  for (const auto& [key, v] : value.items()) out += (out.empty() ? "" : ";") + key + "=" + text(v);
  return out;
}

std::string studyCsvHeader() {
  return "scene,key,value,repeat,seconds_median,seconds_min,seconds_max,rmse_rgba,max_rgba,rmse_t,"
         "max_t,psnr,samples_per_ray,subdivisions_per_ray,depth_cap_hits,sample_cap_hits,"
         "early_terminations,rmse_rgba_spread,settings,width,height,threads,reference";
}

std::vector<StudyRow> runStudy(const StudySpec& spec, const std::function<void(const std::string&)>& log) {
  return runStudyOutcome(spec, log).rows;
}

StudyOutcome runStudyOutcome(const StudySpec& spec, const std::function<void(const std::string&)>& log) {
  if (spec.series.empty()) throw SceneError("study: nothing to vary (give --vary KEY=V1,V2,...)");
  if (spec.repeat < 1) throw SceneError("study: --repeat must be >= 1");
  SceneDocument base = SceneDocument::load(spec.scenePath);
  // Studies measure the error along rays: a scene without a `filter` is studied with one ray
  // per pixel, not the scene-file default's neighbour rule (whose refinement would differ
  // between the reference and the rows). --set filter.* studies image-plane sampling.
  if (!base.has("filter")) base.set("filter", nlohmann::json{{"samples", 1}});
  for (const auto& [key, value] : spec.settings) base.set(key, value);
  // Every varied setting is loaded (and so validated: unknown keys, types, ranges, files)
  // before the (long) reference render, so a typo costs a scene load, not a reference.
  RunScenes runScenes(base, spec.resolution);
  for (const StudySeries& series : spec.series)
    for (const nlohmann::json& value : series.values) {
      SceneDocument patched = base;
      applySeriesValue(patched, series, value);
      runScenes.scene(patched, samplingOnly(series, value));
    }
  // Over MPI ranks (StudyProcesses) every rank renders its share; rank 0 alone touches files.
  const StudyProcesses* procs = spec.processes ? &*spec.processes : nullptr;
  const bool root = !procs || procs->rank == 0;
  const int rank = procs ? procs->rank : 0, ranks = procs ? procs->size : 1;
  if (root) fs::create_directories(spec.outputDir);
  StudyOutcome outcome;

  std::mutex statusMutex;
  const auto status = [&](const std::string& text) {
    if (!spec.status) return;
    std::lock_guard<std::mutex> lock(statusMutex);
    spec.status(text);
  };
  const auto cancelled = [&] { return spec.cancel && spec.cancel(); };

  // An existing CSV must have our columns; checked before the (long) reference render.
  const fs::path csvPath = fs::path(spec.outputDir) / "study.csv";
  const bool fresh = !root || !fs::exists(csvPath) || fs::file_size(csvPath) == 0;
  if (!fresh) {
    std::ifstream in(csvPath);
    std::string header;
    std::getline(in, header);
    if (header != studyCsvHeader())
      throw IoError(csvPath.string() + ": has other columns (an older mfrt?); move it away or use another -o");
  }

  // Reference, cached.
  SceneDocument refDocument = base;
  if (spec.referenceSamples > 1) {
    // Fine image-plane sampling of the ground truth, with the scene's own filter kernel.
    const nlohmann::json& root = refDocument.json();
    if (root.contains("filter") && root["filter"].value("type", "box") == "tensor")
      refDocument.set("filter.type", "gaussian");
    refDocument.set("filter.samples", spec.referenceSamples);
  }
  const Scene refScene = sceneWith(refDocument, spec.resolution);
  // The reference depends on the optics, camera and data, not on how the marcher samples.
  nlohmann::json optics = refDocument.json();
  if (optics.contains("integrator") && optics["integrator"].is_object())
    for (const char* k : kSamplingKeys) optics["integrator"].erase(k);
  optics.erase("output");
  std::ostringstream keyText;
  keyText << optics.dump() << '|' << refScene.camera.width() << 'x' << refScene.camera.height() << '|'
          << spec.referenceTolerance;
  std::ostringstream hash;
  hash << std::hex << std::hash<std::string>{}(keyText.str());
  const fs::path refPath = fs::path(spec.outputDir) / ("reference-" + hash.str() + ".exr");
  outcome.referencePath = refPath.string();
  core::Film reference(1, 1);
  bool cached = root && fs::exists(refPath);
  if (procs) cached = procs->shareFlag(cached);
  if (cached) {
    if (root) reference = filmFromImage(core::readImage(refPath.string()), refPath.string());
    if (procs) reference = procs->shareFilm(reference);
    log("reference: cached " + refPath.string());
  } else {
    char line[160];
    std::snprintf(line, sizeof line, "reference: continuum limit (eq. 18), tolerance %g, %dx%d ...",
                  spec.referenceTolerance, refScene.camera.width(), refScene.camera.height());
    log(line);
    RenderOptions options;
    options.threads = spec.threads;
    options.referenceTolerance = spec.referenceTolerance;
    options.cancel = cancelled;
    const auto start = std::chrono::steady_clock::now();
    options.progress = [&](double fraction) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      char text[128];
      if (fraction > 0.02)
        std::snprintf(text, sizeof text, "reference: %3.0f%%, %.0f s, about %.0f s left", 100.0 * fraction,
                      elapsed, elapsed * (1.0 - fraction) / fraction);
      else
        std::snprintf(text, sizeof text, "reference: %3.0f%%, %.0f s", 100.0 * fraction, elapsed);
      status(text);
    };
    const SceneRenderer refRenderer(refScene);  // built only when not cached
    const RenderResult r = procs ? procs->renderShared(refRenderer, options) : refRenderer.render(options);
    if (r.cancelled || cancelled()) {
      log("reference: interrupted, nothing written");
      outcome.cancelled = true;
      return outcome;
    }
    reference = r.film;
    if (root) core::writeImage(reference, refPath.string(), refScene.background, {{"mfrt:reference", keyText.str()}});
    std::snprintf(line, sizeof line, "reference: %.2f s, %llu rays not converged -> %s", r.renderSeconds,
                  static_cast<unsigned long long>(r.stats.depthCapHits), refPath.string().c_str());
    log(line);
  }

  outcome.csvPath = csvPath.string();
  std::ofstream csv;
  if (root) {
    csv.open(csvPath, std::ios::app);
    if (!csv) throw IoError(csvPath.string() + ": cannot write");
    csv.precision(9);
    if (fresh) csv << studyCsvHeader() << "\n" << std::flush;
  }

  std::string settingsText;
  for (const auto& [key, value] : spec.settings)
    settingsText += (settingsText.empty() ? "" : ";") + key + "=" +
                    (value.is_string() ? value.get<std::string>() : value.dump());

  // The runs in series order; over ranks, run i is rank (i mod N)'s, and each round of N runs
  // ends with a gather so that rank 0 writes the rows in this order as they finish.
  std::vector<std::pair<const StudySeries*, const nlohmann::json*>> runs;
  for (const StudySeries& series : spec.series)
    for (const nlohmann::json& value : series.values) runs.emplace_back(&series, &value);
  const std::size_t total = runs.size();
  for (std::size_t round = 0; round < total; round += std::size_t(ranks)) {
    const std::size_t mine = round + std::size_t(rank);
    nlohmann::json result;  // this rank's run of the round: the row, its CSV line and log line
    if (mine < total) {
      const StudySeries& series = *runs[mine].first;
      const nlohmann::json& value = *runs[mine].second;
      const std::size_t index = mine + 1;
      SceneDocument patched = base;
      applySeriesValue(patched, series, value);
      const SceneRenderer renderer(runScenes.scene(patched, samplingOnly(series, value)));
      const Scene& scene = renderer.scene();
      const std::string valueText = studyValueText(series, value);
      std::vector<double> seconds, rmse;
      std::optional<RenderResult> last;
      for (int k = 0; k < spec.repeat; ++k) {
        if (cancelled()) {
          outcome.cancelled = true;
          return outcome;
        }
        RenderOptions options;
        options.threads = spec.threads;
        options.cancel = cancelled;
        options.progress = [&, k](double fraction) {
          char text[200];
          std::snprintf(text, sizeof text, "[%zu/%zu] %s%s%s, render %d/%d: %3.0f%%", index, total,
                        series.key.c_str(), series.key.empty() ? "" : "=", valueText.c_str(), k + 1, spec.repeat,
                        100.0 * fraction);
          status(text);
        };
        last = renderer.render(options);
        if (last->cancelled) {
          outcome.cancelled = true;
          return outcome;
        }
        seconds.push_back(last->renderSeconds);
        rmse.push_back(core::compareFilms(last->film, reference).rmseRgba);
      }
      std::sort(seconds.begin(), seconds.end());
      StudyRow row;
      row.key = series.key.empty() ? "settings" : series.key;
      row.value = valueText;
      row.medianSeconds = seconds.size() % 2 ? seconds[seconds.size() / 2]
                                             : 0.5 * (seconds[seconds.size() / 2 - 1] + seconds[seconds.size() / 2]);
      row.minSeconds = seconds.front();
      row.maxSeconds = seconds.back();
      row.error = core::compareFilms(last->film, reference);
      row.rmseRgbaSpread = *std::max_element(rmse.begin(), rmse.end()) - *std::min_element(rmse.begin(), rmse.end());
      const double rays = double(std::max<std::uint64_t>(1, last->stats.rays));
      row.samplesPerRay = double(last->stats.samples) / rays;
      row.subdivisionsPerRay = double(last->stats.subdivisions) / rays;
      row.depthCapHits = last->stats.depthCapHits;
      row.sampleCapHits = last->stats.sampleCapHits;
      row.earlyTerminations = last->stats.earlyTerminations;
      std::ostringstream text;
      text.precision(9);
      text << csvEscape(spec.scenePath) << ',' << csvEscape(row.key) << ',' << csvEscape(row.value) << ','
           << spec.repeat << ',' << row.medianSeconds << ',' << row.minSeconds << ',' << row.maxSeconds << ','
           << row.error.rmseRgba << ',' << row.error.maxRgba << ',' << row.error.rmseT << ',' << row.error.maxT
           << ',' << row.error.psnr << ',' << row.samplesPerRay << ',' << row.subdivisionsPerRay << ','
           << row.depthCapHits << ',' << row.sampleCapHits << ',' << row.earlyTerminations << ','
           << row.rmseRgbaSpread << ',' << csvEscape(settingsText) << ',' << scene.camera.width() << ','
           << scene.camera.height() << ',' << spec.threads << ',' << refPath.filename().string() << "\n";
      char line[320];
      std::snprintf(line, sizeof line,
                    "[%zu/%zu] %s%s%s: %.3f s, rmse %.3g, max %.3g, %.1f samples/ray, %.2f subdiv/ray%s",
                    index, total, series.key.c_str(), series.key.empty() ? "" : "=", row.value.c_str(), row.medianSeconds, row.error.rmseRgba,
                    row.error.maxRgba, row.samplesPerRay, row.subdivisionsPerRay,
                    procs ? (" (rank " + std::to_string(rank) + ")").c_str() : "");
      result = {{"csv", text.str()}, {"log", line}, {"row", studyRowToJson(row)}};
    }
    std::vector<std::string> texts;
    if (procs) texts = procs->gather(result.is_null() ? std::string() : result.dump());
    else texts.push_back(result.dump());
    if (!root) continue;
    for (const std::string& t : texts) {
      if (t.empty()) continue;
      const nlohmann::json r = nlohmann::json::parse(t);
      // One write and flush per row: an interrupted study keeps whole rows only.
      csv << r["csv"].get<std::string>() << std::flush;
      if (!csv) throw IoError(csvPath.string() + ": write failed");
      log(r["log"].get<std::string>());
      outcome.rows.push_back(studyRowFromJson(r["row"]));
    }
  }
  return outcome;
}

}  // namespace mfrt::tools
