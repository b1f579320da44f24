// See study.h. The reference film is cached as DIR/reference-<hash>.exr, keyed by the
// patched scene text, resolution and tolerance, so reruns and several invocations into
// one folder pay for it once.
#include "scenes/study.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "core/image_writer.h"
#include "scenes/renderer.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"

namespace mfrt::scenes {
namespace fs = std::filesystem;
namespace {

Scene sceneWith(const nlohmann::json& base, const std::string& path, const std::optional<IVec2>& resolution) {
  Scene scene = parseScene(base.dump(), path);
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

std::string csvEscape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string studyCsvHeader() {
  return "scene,key,value,repeat,seconds_median,seconds_min,seconds_max,rmse_rgba,max_rgba,rmse_t,"
         "max_t,psnr,samples_per_ray,subdivisions_per_ray,depth_cap_hits,sample_cap_hits,"
         "early_terminations";
}

std::vector<StudyRow> runStudy(const StudySpec& spec, const std::function<void(const std::string&)>& log) {
  if (spec.series.empty()) throw SceneError("study: nothing to vary (give --vary KEY=V1,V2,...)");
  if (spec.repeat < 1) throw SceneError("study: --repeat must be >= 1");
  nlohmann::json base = readSceneJson(spec.scenePath);
  for (const auto& [key, value] : spec.settings) applySetting(base, key, value);
  fs::create_directories(spec.outputDir);

  // Reference, cached.
  const Scene refScene = sceneWith(base, spec.scenePath, spec.resolution);
  // The reference depends on the optics, camera and data, not on how the marcher samples.
  nlohmann::json optics = base;
  if (optics.contains("integrator") && optics["integrator"].is_object())
    for (const char* k : {"step", "maxSubdivisionDepth", "transparencyThreshold", "maxSamplesPerRay",
                          "terminationTransparency"})
      optics["integrator"].erase(k);
  optics.erase("output");
  std::ostringstream keyText;
  keyText << optics.dump() << '|' << refScene.camera.width() << 'x' << refScene.camera.height() << '|'
          << spec.referenceTolerance;
  std::ostringstream hash;
  hash << std::hex << std::hash<std::string>{}(keyText.str());
  const fs::path refPath = fs::path(spec.outputDir) / ("reference-" + hash.str() + ".exr");
  core::Film reference(1, 1);
  if (fs::exists(refPath)) {
    reference = filmFromImage(core::readImage(refPath.string()), refPath.string());
    log("reference: cached " + refPath.string());
  } else {
    log("reference: continuum limit (eq. 18), tolerance " + std::to_string(spec.referenceTolerance) + " ...");
    RenderOptions options;
    options.threads = spec.threads;
    options.referenceTolerance = spec.referenceTolerance;
    const RenderResult r = Renderer(refScene).render(options);
    reference = r.film;
    core::writeImage(reference, refPath.string(), refScene.background, {{"reference", keyText.str()}});
    log("reference: " + std::to_string(r.renderSeconds) + " s, " +
        std::to_string(r.stats.depthCapHits) + " rays not converged -> " + refPath.string());
  }

  const fs::path csvPath = fs::path(spec.outputDir) / "study.csv";
  const bool fresh = !fs::exists(csvPath);
  std::ofstream csv(csvPath, std::ios::app);
  if (!csv) throw IoError(csvPath.string() + ": cannot write");
  if (fresh) csv << studyCsvHeader() << "\n" << std::flush;

  std::vector<StudyRow> rows;
  for (const StudySeries& series : spec.series)
    for (const nlohmann::json& value : series.values) {
      nlohmann::json patched = base;
      applySetting(patched, series.key, value);
      const Scene scene = sceneWith(patched, spec.scenePath, spec.resolution);
      const Renderer renderer(scene);
      RenderOptions options;
      options.threads = spec.threads;
      std::vector<double> seconds;
      std::optional<RenderResult> last;
      for (int k = 0; k < spec.repeat; ++k) {
        last = renderer.render(options);
        seconds.push_back(last->renderSeconds);
      }
      std::sort(seconds.begin(), seconds.end());
      StudyRow row;
      row.key = series.key;
      row.value = value.is_string() ? value.get<std::string>() : value.dump();
      row.medianSeconds = seconds[seconds.size() / 2];
      row.minSeconds = seconds.front();
      row.maxSeconds = seconds.back();
      row.error = core::compareFilms(last->film, reference);
      const double rays = double(std::max<std::uint64_t>(1, last->stats.rays));
      row.samplesPerRay = double(last->stats.samples) / rays;
      row.subdivisionsPerRay = double(last->stats.subdivisions) / rays;
      row.depthCapHits = last->stats.depthCapHits;
      row.sampleCapHits = last->stats.sampleCapHits;
      row.earlyTerminations = last->stats.earlyTerminations;
      csv << csvEscape(spec.scenePath) << ',' << csvEscape(row.key) << ',' << csvEscape(row.value) << ','
          << spec.repeat << ',' << row.medianSeconds << ',' << row.minSeconds << ',' << row.maxSeconds << ','
          << row.error.rmseRgba << ',' << row.error.maxRgba << ',' << row.error.rmseT << ',' << row.error.maxT
          << ',' << row.error.psnr << ',' << row.samplesPerRay << ',' << row.subdivisionsPerRay << ','
          << row.depthCapHits << ',' << row.sampleCapHits << ',' << row.earlyTerminations << "\n"
          << std::flush;
      char line[256];
      std::snprintf(line, sizeof line, "%s=%s: %.3f s, rmse %.3g, max %.3g, %.1f samples/ray, %.2f subdiv/ray",
                    row.key.c_str(), row.value.c_str(), row.medianSeconds, row.error.rmseRgba,
                    row.error.maxRgba, row.samplesPerRay, row.subdivisionsPerRay);
      log(line);
      rows.push_back(row);
    }
  return rows;
}

}  // namespace mfrt::scenes
