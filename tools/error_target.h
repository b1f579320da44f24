// Accuracy as an input (issue 20): `mfrt render SCENE --max-error E` chooses the sampling
// settings (step, adaptive rule, its threshold and depth) that meet E at the least time, from
// a pilot search (tools/pareto.h) of the same scene at reduced resolution, renders with them
// and reports the frame's estimated error; `--check` measures the true error on random pixels.
//
// What E bounds: the error along the pixels' rays against the continuum limit (eq. 18) of the
// same rays, in premultiplied RGBA: the RMSE over all pixels and channels (ErrorNorm::Rmse), or
// the largest channel difference of any pixel (ErrorNorm::Max); this file chooses the ray
// settings. The shadows' and the image plane's shares of E, when E covers them, are chosen in
// tools/error_budget.h; otherwise image-plane sampling is the scene's own (one ray per pixel
// when the scene file has no `filter`, as in studies) and shadows are the scene's own method.
//
// Why a pilot: the pilot's rays are a uniform subsample of the frame's image plane, so its
// RMSE estimates the frame's (docs/studies.md, "Accuracy as an input", measures both), while a
// pilot of ~4800 rays costs milliseconds per setting. Its continuum reference is rendered once
// and cached with the search.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/film.h"
#include "core/math.h"
#include "tools/pareto.h"

namespace mfrt {
class SceneRenderer;
}

namespace mfrt::tools {

/// The smallest E taken: the reference it is measured against runs at E / 20 (below 1e-5).
constexpr double kMinMaxError = 1e-6;

/// E from command-line text: a number ("0.004", "4e-3") or a fraction ("1/255"), finite, in
/// [kMinMaxError, 1). Throws SceneError naming `option` and the text otherwise (negative, zero,
/// NaN, inf, not a number, too small or too large).
double parseMaxError(const std::string& text, const std::string& option = "--max-error");

/// Tolerance of the continuum reference that E is measured against: min(1e-5, E / 20).
double referenceToleranceFor(double maxError);

/// Tolerance of --check's reference: E / 100, and at least referenceToleranceFor(E). Looser
/// than the pilot's where E allows: a lit volume's continuum converges slowly (its shading
/// jumps at cell faces) and with converged shadow rays and the pixel-area filter a checked
/// pixel costs N x N such rays, each sample with a fine shadow ray.
double checkToleranceFor(double maxError);

/// "rmse" or "max". Throws SceneError otherwise.
ErrorNorm parseErrorNorm(const std::string& text);

/// The pilot's frame: the scene's resolution scaled so that about `rays` pixels remain
/// (aspect kept, at least 16 pixels per side, never larger than the frame).
IVec2 pilotResolution(IVec2 frame, int rays = 4800);

/// The pilot's measured errors are divided into E by this before a setting is accepted: the
/// frame's RMSE differs from the pilot's by sampling (a few percent on the study scenes), and
/// the largest pixel error of a larger frame can exceed the pilot's largest.
constexpr double kRmseMargin = 1.25;
constexpr double kMaxMargin = 2.0;

struct ErrorChoice {
  nlohmann::json settings;   ///< dotted keys -> values to apply (from the pilot's row)
  StudyRow pilot;            ///< the chosen setting's pilot measurement
  double estimatedError = 0.0;  ///< the pilot's error in the chosen norm
  std::size_t searched = 0, meeting = 0;  ///< candidates, and those within E / margin
  IVec2 pilotResolution{0, 0};
  bool cached = false;       ///< the pilot was read from its cache
  std::string why;           ///< one line: what was chosen and why
  /// With parts beyond the rays (tools/error_budget.h): each part's chosen option and its
  /// error, the ray pilot's first; estimatedError is their sum.
  struct Part {
    std::string name, settings;
    double error = 0.0;
  };
  std::vector<Part> parts;
  double predictedSeconds = 0.0;  ///< of the frame, from the pilot (0 without parts)
  /// Settings of the truth E is measured against beyond the continuum along rays (converged
  /// shadows, the pixel-area filter): what --check's reference applies. Empty object: none.
  nlohmann::json truth = nlohmann::json::object();
};

/// The cheapest (pilot median time) candidate of `pilot` whose error in `norm` is within
/// E / margin. Throws SceneError when none is, naming the best error the search reached.
ErrorChoice chooseSettings(const ParetoOutcome& pilot, double maxError, ErrorNorm norm);

/// The true error of `film` (a frame of `renderer`) on `pixels` pixels drawn at random
/// (seeded, so a rerun checks the same pixels), each rendered again by the continuum-limit
/// reference at `tolerance`: RMSE over those pixels' premultiplied RGBA and their largest
/// channel difference.
struct ErrorCheck {
  std::size_t pixels = 0;
  double rmseRgba = 0.0, maxRgba = 0.0;
  double seconds = 0.0;
};
ErrorCheck checkAgainstReference(const SceneRenderer& renderer, const core::Film& film, std::size_t pixels,
                                 double tolerance, int threads, unsigned seed = 20);

/// The pilot's cache folder for a scene when --pilot-dir is not given:
/// $XDG_CACHE_HOME/mfrt/pilots (else ~/.cache/mfrt/pilots), one subfolder per search key.
std::string defaultPilotDir(const std::string& key);

}  // namespace mfrt::tools
