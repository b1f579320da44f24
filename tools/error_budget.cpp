// See error_budget.h.
#include "tools/error_budget.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "core/errors.h"
#include "core/output_file.h"
#include "core/parallel.h"
#include "scenes/mfrt.h"

namespace mfrt::tools {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// Bumped whenever the options or the probe change, so older caches are not taken for them.
constexpr int kBudgetVersion = 2;
constexpr int kTimingTile = 8;

/// A probe's premultiplied RGBA, pixel after pixel, and what it cost.
struct Probe {
  std::vector<float> rgba;
  double seconds = 0.0;       ///< median over the repeats
  double setupSeconds = 0.0;  ///< the renderer's construction
};

/// `document` rendered at `resolution`: the whole frame, or only `tiles` (each on one thread,
/// the tiles spread over `threads`), `repeat` times.
Probe renderProbe(const SceneDocument& document, IVec2 resolution, const std::vector<TileRect>& tiles, int threads,
                  int repeat) {
  Scene scene = document.parse();
  scene.camera = scene.camera.withResolution(resolution.x, resolution.y);
  const auto built = Clock::now();
  const SceneRenderer renderer(std::move(scene));
  Probe probe;
  probe.setupSeconds = std::chrono::duration<double>(Clock::now() - built).count();
  std::vector<double> seconds;
  for (int k = 0; k < std::max(1, repeat); ++k) {
    const auto start = Clock::now();
    if (tiles.empty()) {
      RenderOptions options;
      options.threads = threads;
      const RenderResult r = renderer.render(options);
      seconds.push_back(r.renderSeconds);
      probe.rgba.resize(std::size_t(resolution.x) * std::size_t(resolution.y) * 4);
      for (int y = 0; y < resolution.y; ++y)
        for (int x = 0; x < resolution.x; ++x) {
          const Vec4 c = r.film.rgba(x, y);
          for (int i = 0; i < 4; ++i) probe.rgba[(std::size_t(y) * resolution.x + x) * 4 + i] = c[i];
        }
      continue;
    }
    std::vector<std::size_t> offset(tiles.size() + 1, 0);
    for (std::size_t i = 0; i < tiles.size(); ++i)
      offset[i + 1] = offset[i] + std::size_t(tiles[i].x1 - tiles[i].x0) * std::size_t(tiles[i].y1 - tiles[i].y0);
    std::vector<float> rgbat(offset.back() * 5);
    core::parallelForTiles(int(tiles.size()), 1, 1, threads, [&](const TileRect& t) {
      RenderOptions options;
      options.threads = 1;
      for (int i = t.x0; i < t.x1; ++i) renderer.renderTile(tiles[std::size_t(i)], &rgbat[offset[std::size_t(i)] * 5], 0, options);
    });
    seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    probe.rgba.resize(offset.back() * 4);
    for (std::size_t p = 0; p < offset.back(); ++p)
      for (int i = 0; i < 4; ++i) probe.rgba[p * 4 + i] = rgbat[p * 5 + i];
  }
  std::sort(seconds.begin(), seconds.end());
  probe.seconds = seconds[seconds.size() / 2];
  return probe;
}

/// RMSE over pixels and channels, and the largest channel difference.
std::pair<double, double> difference(const std::vector<float>& a, const std::vector<float>& b) {
  double sum = 0.0, big = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = double(a[i]) - double(b[i]);
    sum += d * d;
    big = std::max(big, std::abs(d));
  }
  return {a.empty() ? 0.0 : std::sqrt(sum / double(a.size())), big};
}

/// "k1=v1;k2=v2", as a study row of a joint series writes its settings (tools/study.h).
std::string settingsText(const nlohmann::json& settings) { return studyValueText(StudySeries{}, settings); }

/// The scene as the parts probe it: `spec`'s scene after its --set list, one ray per pixel
/// unless it sets a filter, at the probe ray setting.
SceneDocument probeDocument(const StudySpec& spec) {
  SceneDocument document = SceneDocument::load(spec.scenePath);
  if (!document.has("filter")) document.set("filter", nlohmann::json{{"samples", 1}});
  for (const auto& [key, value] : spec.settings) document.set(key, value);
  const nlohmann::json probe = probeRaySettings();  // kept alive: items() refers to it
  for (const auto& [key, value] : probe.items()) document.set(key, value);
  return document;
}

BudgetOption optionWith(nlohmann::json settings) {
  BudgetOption o;
  o.text = settingsText(settings);
  o.settings = std::move(settings);
  return o;
}

nlohmann::json optionToJson(const BudgetOption& o) {
  return {{"settings", o.settings}, {"rmse", o.rmse}, {"max", o.max}, {"seconds", o.seconds},
          {"setupSeconds", o.setupSeconds}};
}

BudgetOption optionFromJson(const nlohmann::json& j) {
  BudgetOption o;
  o.settings = j.at("settings");
  o.text = settingsText(o.settings);
  o.rmse = j.at("rmse").get<double>();
  o.max = j.at("max").get<double>();
  o.seconds = j.at("seconds").get<double>();
  o.setupSeconds = j.at("setupSeconds").get<double>();
  return o;
}

/// DIR/budget-<name>-<hash of key>.json, read when it holds `key` and its reference converged
/// to `tolerance` or tighter (a pilot for a smaller E serves every larger one).
fs::path cachePath(const StudySpec& spec, const std::string& name, const std::string& key) {
  std::ostringstream hash;
  hash << std::hex << std::hash<std::string>{}(key);
  return fs::path(spec.outputDir) / ("budget-" + name + "-" + hash.str() + ".json");
}

std::optional<BudgetPart> readCache(const fs::path& path, const std::string& key, double tolerance) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    std::ifstream in(path);
    nlohmann::json j;
    in >> j;
    if (j.value("key", std::string()) != key || !(j.at("tolerance").get<double>() <= tolerance)) return std::nullopt;
    BudgetPart part;
    part.name = j.at("name").get<std::string>();
    for (const nlohmann::json& o : j.at("options")) part.options.push_back(optionFromJson(o));
    part.baseline = j.at("baseline").get<std::size_t>();
    part.reference = j.at("reference");
    part.referenceText = j.at("referenceText").get<std::string>();
    part.referenceChange = j.at("referenceChange").get<double>();
    part.resolution = IVec2(j.at("width").get<int>(), j.at("height").get<int>());
    part.pixels = j.at("pixels").get<std::size_t>();
    part.cached = true;
    return part;
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable or older: measured again
  }
}

void writeCache(const fs::path& path, const std::string& key, double tolerance, const BudgetPart& part) {
  nlohmann::json j = {{"key", key},
                      {"tolerance", tolerance},
                      {"name", part.name},
                      {"baseline", part.baseline},
                      {"reference", part.reference},
                      {"referenceText", part.referenceText},
                      {"referenceChange", part.referenceChange},
                      {"width", part.resolution.x},
                      {"height", part.resolution.y},
                      {"pixels", part.pixels},
                      {"options", nlohmann::json::array()}};
  for (const BudgetOption& o : part.options) j["options"].push_back(optionToJson(o));
  fs::create_directories(path.parent_path());
  core::writeFileSafely(path.string(), j.dump(1) + "\n", "error budget cache");
}

/// Renders every option of `part` (settings set on `document`) on `rects` (empty: the whole
/// frame) against `reference`; times it there too, or on `timing` when given.
void measureOptions(BudgetPart& part, const SceneDocument& document, const std::vector<float>& reference,
                    IVec2 resolution, const std::vector<TileRect>& rects, const std::vector<TileRect>& timing,
                    const StudySpec& spec, const std::function<void(const std::string&)>& status) {
  // One untimed render first: the first timed option is the baseline every other is divided
  // by, and a cold first render (caches, page faults, thread start) made it look slow.
  if (!part.options.empty()) {
    SceneDocument d = document;
    for (const auto& [key, value] : part.options[0].settings.items()) d.set(key, value);
    renderProbe(d, resolution, timing.empty() ? rects : timing, spec.threads, 1);
  }
  for (std::size_t i = 0; i < part.options.size(); ++i) {
    BudgetOption& o = part.options[i];
    if (status) status(part.name + " " + std::to_string(i + 1) + "/" + std::to_string(part.options.size()) + ": " + o.text);
    SceneDocument d = document;
    for (const auto& [key, value] : o.settings.items()) d.set(key, value);
    const Probe p = renderProbe(d, resolution, rects, spec.threads, timing.empty() ? spec.repeat : 1);
    std::tie(o.rmse, o.max) = difference(p.rgba, reference);
    const Probe timed = timing.empty() ? p : renderProbe(d, resolution, timing, spec.threads, spec.repeat);
    o.seconds = timed.seconds;
    o.setupSeconds = timed.setupSeconds;
  }
}

/// `count` distinct `size` x `size` cells of `frame`'s grid of that size (cut at its edges),
/// drawn at random (seeded), in row order.
std::vector<TileRect> randomRects(IVec2 frame, int size, int count, unsigned seed) {
  const int cellsX = (frame.x + size - 1) / size, cellsY = (frame.y + size - 1) / size;
  std::vector<int> cells(std::size_t(cellsX) * std::size_t(cellsY));
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = int(i);
  std::mt19937_64 rng(seed);
  const std::size_t n = std::min(cells.size(), std::size_t(std::max(1, count)));
  for (std::size_t i = 0; i < n; ++i) {  // a partial Fisher-Yates shuffle
    std::uniform_int_distribution<std::size_t> pick(i, cells.size() - 1);
    std::swap(cells[i], cells[pick(rng)]);
  }
  cells.resize(n);
  std::sort(cells.begin(), cells.end());
  std::vector<TileRect> rects;
  for (int c : cells) {
    const int cx = c % cellsX, cy = c / cellsX;
    rects.push_back({cx * size, cy * size, std::min(frame.x, (cx + 1) * size), std::min(frame.y, (cy + 1) * size)});
  }
  return rects;
}

double normOf(const std::pair<double, double>& d, ErrorNorm norm) { return norm == ErrorNorm::Rmse ? d.first : d.second; }

}  // namespace

ErrorScope parseErrorIncludes(const std::string& text) {
  ErrorScope scope{false, false};
  if (text == "none") return scope;
  std::stringstream items(text);
  std::string item;
  bool any = false;
  while (std::getline(items, item, ',')) {
    if (item == "shadows") scope.shadows = true;
    else if (item == "image-plane") scope.imagePlane = true;
    else
      throw SceneError("--error-includes '" + text + "': unknown part '" + item +
                       "'; expected a comma-separated list of shadows and image-plane, or none");
    any = true;
  }
  if (!any) throw SceneError("--error-includes '': expected shadows, image-plane, both (comma-separated) or none");
  return scope;
}

nlohmann::json probeRaySettings() { return {{"integrator.step", 1.0}, {"integrator.maxSubdivisionDepth", 0}}; }

std::optional<BudgetPart> measureShadowPart(const StudySpec& pilot, double tolerance, ErrorNorm norm,
                                            const std::function<void(const std::string&)>& status) {
  SceneDocument document = probeDocument(pilot);
  if (!document.has("shadows") || !pilot.resolution) return std::nullopt;
  const IVec2 resolution = *pilot.resolution;
  std::ostringstream key;
  key << "budget " << kBudgetVersion << "|shadows|" << document.json().dump() << '|' << resolution.x << 'x'
      << resolution.y << '|' << int(norm);
  const fs::path path = cachePath(pilot, "shadows", key.str());
  if (auto cached = readCache(path, key.str(), tolerance)) return cached;

  BudgetPart part;
  part.name = "shadows";
  part.resolution = resolution;
  part.pixels = std::size_t(resolution.x) * std::size_t(resolution.y);
  // The reference: shadow rays at a step halved from 0.5 voxels until the probe changes by
  // less than the tolerance (at least to 0.125; linear spans converge as step^2, so the last
  // level's own error is about a third of its change).
  const auto shadowRays = [](double step) {
    return nlohmann::json{{"shadows", {{"method", "rays"}, {"step", step}}}};
  };
  const auto probeAt = [&](double step) {
    SceneDocument d = document;
    d.set("shadows", shadowRays(step)["shadows"]);
    return renderProbe(d, resolution, {}, pilot.threads, 1).rgba;
  };
  double step = 0.5;
  std::vector<float> previous = probeAt(step);
  std::vector<float> reference = previous;
  double change = std::numeric_limits<double>::infinity();
  for (int level = 1; level <= 6; ++level) {
    step *= 0.5;
    if (status) status("shadows: reference, shadow rays at step " + std::to_string(step));
    reference = probeAt(step);
    change = normOf(difference(reference, previous), norm);
    previous = reference;
    if (level >= 2 && change < tolerance) break;
  }
  part.reference = shadowRays(step);
  part.referenceChange = change;
  char text[200];
  std::snprintf(text, sizeof text, "shadow rays at step %g voxels (the last halving changed the probe by %.2g)",
                step, change);
  part.referenceText = text;

  // The scene's own shadows first (the ray pilot's times are measured with them), then the grid.
  part.options.push_back(optionWith(nlohmann::json{{"shadows", document.get("shadows")}}));
  for (double s : {8.0, 4.0, 2.0, 1.0, 0.5, 0.25}) part.options.push_back(optionWith(shadowRays(s)));
  for (int resolutionPoints : {32, 64, 128})
    for (double s : {2.0, 0.5})
      part.options.push_back(optionWith(
          nlohmann::json{{"shadows", {{"method", "field"}, {"fieldResolution", resolutionPoints}, {"step", s}}}}));
  part.baseline = 0;
  measureOptions(part, document, reference, resolution, {}, {}, pilot, status);
  writeCache(path, key.str(), tolerance, part);
  return part;
}

BudgetPart measureImagePlanePart(const StudySpec& spec, IVec2 frame, double tolerance, ErrorNorm norm,
                                 const std::function<void(const std::string&)>& status, int pixelCount,
                                 int timingTiles) {
  SceneDocument document = probeDocument(spec);
  // The kernel whose pixel-area integral is the truth: the scene's (a tensor filter stands for
  // its Gaussian), box when the scene sets none.
  const nlohmann::json& own = document.get("filter");  // probeDocument sets one
  std::string type = own.value("type", "box");
  if (type == "tensor") type = "gaussian";
  nlohmann::json kernel = {{"type", type}};
  for (const char* k : {"sigma", "radius"})
    if (own.contains(k)) kernel[k] = own[k];
  const bool gaussian = kernel["type"] == "gaussian";
  const auto filter = [&](int samples, std::optional<double> threshold) {
    nlohmann::json f = kernel;
    f["samples"] = samples;
    if (threshold) f["neighbourThreshold"] = *threshold;
    return nlohmann::json{{"filter", f}};
  };

  // The error on random pixels of the full frame (a pixel renders alone as in the frame, the
  // neighbour rule tracing its neighbours' centre rays): edges are few, and pixels spread over
  // the frame sample them with far less variance than whole tiles do. The time on many small
  // random tiles (8 x 8), where neighbours' centre rays are mostly shared as in the frame and
  // the refined pixels are sampled about as the frame has them (8 large tiles missed them).
  const std::vector<TileRect> pixelRects = randomRects(frame, 1, pixelCount, 29);
  const std::vector<TileRect> tiles = randomRects(frame, kTimingTile, timingTiles, 31);
  const std::size_t count = pixelRects.size();

  std::ostringstream key;
  key << "budget " << kBudgetVersion << "|image plane|" << document.json().dump() << '|' << frame.x << 'x'
      << frame.y << '|' << count << '|' << tiles.size() << '|' << int(norm);
  const fs::path path = cachePath(spec, "image-plane", key.str());
  if (auto cached = readCache(path, key.str(), tolerance)) return *cached;

  BudgetPart part;
  part.name = "image plane";
  part.resolution = frame;
  part.pixels = count;
  // The reference: N x N rays per pixel, N = 4, 8, 16, until two agree within the tolerance
  // (stratified samples of an edge converge as 1/N, so the last level's own error is about
  // its change).
  const auto probeAt = [&](int samples) {
    SceneDocument d = document;
    d.set("filter", filter(samples, std::nullopt)["filter"]);
    return renderProbe(d, frame, pixelRects, spec.threads, 1).rgba;
  };
  int samples = 4;
  std::vector<float> previous = probeAt(samples), reference = previous;
  double change = std::numeric_limits<double>::infinity();
  for (int next : {8, 16, 32}) {
    if (status) status("image plane: reference, " + std::to_string(next) + "x" + std::to_string(next) + " rays per pixel");
    reference = probeAt(next);
    change = normOf(difference(reference, previous), norm);
    previous = reference;
    samples = next;
    if (change < tolerance) break;
  }
  part.reference = filter(samples, std::nullopt);
  part.referenceChange = change;
  char text[240];
  std::snprintf(text, sizeof text,
                "%dx%d rays per pixel, %s kernel, on %zu random pixels of the %dx%d frame (the last doubling "
                "changed the probe by %.2g)",
                samples, samples, kernel["type"].get<std::string>().c_str(), count, frame.x, frame.y, change);
  part.referenceText = text;

  part.options.push_back(optionWith(filter(1, std::nullopt)));  // the ray pilot's one ray per pixel
  for (int n : {2, 3, 4, 6, 8}) {
    part.options.push_back(optionWith(filter(n, std::nullopt)));
    for (double t : {0.1, 0.03, 0.01}) part.options.push_back(optionWith(filter(n, t)));
  }
  if (gaussian) {
    nlohmann::json tensor = kernel;
    tensor["type"] = "tensor";
    part.options.push_back(optionWith(nlohmann::json{{"filter", tensor}}));
  }
  part.baseline = 0;
  measureOptions(part, document, reference, frame, pixelRects, tiles, spec, status);
  writeCache(path, key.str(), tolerance, part);
  return part;
}

ErrorChoice chooseWithBudget(const ParetoOutcome& rays, const std::vector<BudgetPart>& parts, double maxError,
                             ErrorNorm norm, double frameScale) {
  if (parts.empty()) return chooseSettings(rays, maxError, norm);
  const double margin = norm == ErrorNorm::Rmse ? kRmseMargin : kMaxMargin;
  const double accept = maxError / margin;
  const char* normName = norm == ErrorNorm::Rmse ? "RMSE" : "max";

  // Every combination: a ray row and one option per part (an odometer over the parts).
  std::vector<std::size_t> pick(parts.size(), 0), best;
  std::size_t bestRow = 0, combinations = 0, meeting = 0;
  double bestSeconds = std::numeric_limits<double>::infinity(), bestError = 0.0;
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < rays.rows.size(); ++r) {
    std::fill(pick.begin(), pick.end(), 0);
    for (;;) {
      double error = rowError(rays.rows[r], norm), factor = 1.0, setup = 0.0;
      for (std::size_t p = 0; p < parts.size(); ++p) {
        const BudgetOption& o = parts[p].options[pick[p]];
        const BudgetOption& base = parts[p].options[parts[p].baseline];
        // The reference's own error, about its last change, counts too (error_budget.h).
        error += o.error(norm) + parts[p].referenceChange;
        factor *= base.seconds > 0.0 ? o.seconds / base.seconds : 1.0;
        setup += o.setupSeconds;
      }
      ++combinations;
      least = std::min(least, error);
      if (error <= accept) {
        ++meeting;
        const double seconds = rays.rows[r].medianSeconds * frameScale * factor + setup;
        if (seconds < bestSeconds) {
          bestSeconds = seconds;
          bestError = error;
          bestRow = r;
          best = pick;
        }
      }
      std::size_t p = 0;
      while (p < parts.size() && ++pick[p] == parts[p].options.size()) pick[p++] = 0;
      if (p == parts.size()) break;
    }
  }
  if (best.empty()) {
    std::string names = "rays";
    for (const BudgetPart& p : parts) names += ", " + p.name;
    char text[400];
    std::snprintf(text, sizeof text,
                  "--max-error %.4g (%s): no combination of the search reaches it; the least summed error of %zu "
                  "combinations (%s) is %.3g (accepted: %.3g, E / %.2f); ask for at least %.2g",
                  maxError, normName, combinations, names.c_str(),
                  least, accept, margin, least * margin);
    throw SceneError(text);
  }
  ErrorChoice choice;
  const StudyRow& row = rays.rows[bestRow];
  choice.searched = combinations;
  choice.meeting = meeting;
  choice.pilotResolution = rays.resolution;
  choice.cached = rays.cached;
  choice.pilot = row;
  choice.settings = settingsOfRow(row);
  choice.estimatedError = bestError;
  choice.predictedSeconds = bestSeconds;
  choice.parts.push_back({"rays", row.value, rowError(row, norm)});
  std::string partsText;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const BudgetOption& o = parts[p].options[best[p]];
    for (const auto& [key, value] : o.settings.items()) choice.settings[key] = value;
    for (const auto& [key, value] : parts[p].reference.items()) choice.truth[key] = value;
    choice.parts.push_back({parts[p].name, o.text, o.error(norm) + parts[p].referenceChange});
    char text[400];
    std::snprintf(text, sizeof text, "; %s %s, %.3g against %s, %.3g with it", parts[p].name.c_str(),
                  o.text.c_str(), o.error(norm), parts[p].referenceText.c_str(),
                  o.error(norm) + parts[p].referenceChange);
    partsText += text;
  }
  char text[640];
  std::snprintf(text, sizeof text,
                "chose rays %s, %s %.3g on the %dx%d pilot%s; summed %.3g (accepted up to %.3g = E / %.2f), the "
                "fastest predicted (%.3g s) of %zu of %zu combinations that meet it",
                row.value.c_str(), normName, rowError(row, norm), rays.resolution.x, rays.resolution.y,
                partsText.c_str(), bestError, accept, margin, bestSeconds, meeting, combinations);
  choice.why = text;
  return choice;
}

}  // namespace mfrt::tools
