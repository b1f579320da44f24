// What `mfrt render --max-error E` chooses beyond the sampling along rays (issue 20): the
// shadow method and resolution, and the image-plane filter, each as a part of E's budget.
//
// The frame's error against the truth splits into the error along the rays (the ray pilot of
// tools/error_target.h: each setting against the continuum limit of the same rays, with the
// pilot's own shadows and one ray per pixel), the error of the shadows (against converged
// shadows) and the error of the image plane (against the pixel's area integral under the
// scene's kernel). RMSE and the largest pixel error are norms, so by the triangle inequality
// the frame's error is at most the sum of the three; the choice keeps that sum within E / margin.
//
// Each part is measured at one probe ray setting (fixed step 1 voxel) against its own
// reference, refined until the probe changes by less than E / 20 (or to its finest level);
// that last change, about the reference's own error, is added to the part's error:
// - shadows (a scene with `shadows`): shadow rays at steps 8 to 0.25 voxels, and the shadow
//   grid at 32, 64 and 128 points per edge with its rays at step 2 and 0.5 (256 took 11-22 s
//   to build on smoke_bunny_lit, more than the frames a pilot is for cost), against shadow
//   rays at a step halved from 0.5 voxels (to at least 0.125); on the ray pilot's frame;
// - image plane (asked for with --error-includes image-plane): the scene's kernel (box when
//   the scene sets no filter) at 1 to 8 x 8 rays, every pixel or by the neighbour rule, and
//   the tensor filter for a Gaussian kernel, against 4 x 4, 8 x 8, 16 x 16, 32 x 32 rays until
//   two agree; on random pixels of the full-resolution frame (aliasing depends on it), timed
//   on random 8 x 8 tiles of it.
// Each option's time is its probe time relative to the scene's own option; the shadow grid's
// build is added as it is (it does not grow with the frame).
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/math.h"
#include "tools/error_target.h"
#include "tools/pareto.h"
#include "tools/study.h"

namespace mfrt::tools {

/// Which parts of the frame's error E covers besides the error along the rays.
struct ErrorScope {
  bool shadows = true;      ///< the shadows' discretization (when the scene has `shadows`)
  bool imagePlane = false;  ///< the image plane against the pixel's area integral
};

/// `--error-includes` text: a comma-separated list of "shadows" and "image-plane", or "none".
/// Throws SceneError naming the option and the item otherwise.
ErrorScope parseErrorIncludes(const std::string& text);

/// One option of a part: the settings it applies, its error against the part's converged
/// reference and its cost, both measured at the probe ray setting.
struct BudgetOption {
  nlohmann::json settings;   ///< dotted keys -> values
  std::string text;          ///< "k1=v1;k2=v2"
  double rmse = 0.0, max = 0.0;  ///< premultiplied RGBA against the part's reference
  double seconds = 0.0;      ///< median render seconds of the probe
  double setupSeconds = 0.0; ///< the renderer's construction (the shadow grid's build)
  double error(ErrorNorm norm) const { return norm == ErrorNorm::Rmse ? rmse : max; }
};

/// A part of the budget, measured.
struct BudgetPart {
  std::string name;          ///< "shadows", "image plane"
  std::vector<BudgetOption> options;
  std::size_t baseline = 0;  ///< the option whose probe time the ray pilot's times stand for
  nlohmann::json reference;  ///< the converged reference's settings (for --check's truth)
  std::string referenceText; ///< what it is and how far it had converged
  double referenceChange = 0.0;  ///< the probe's change over the reference's last halving
  IVec2 resolution{0, 0};    ///< of the probe frame (shadows) or the full frame (image plane)
  std::size_t pixels = 0;    ///< pixels the probe measures
  bool cached = false;
};

/// The probe ray setting every part is measured at.
nlohmann::json probeRaySettings();

/// The shadow part of `pilot`'s scene (pilot.resolution, settings, threads, repeat; its cache
/// in pilot.outputDir), or nothing when the scene has no `shadows`. The reference converges to
/// within `tolerance` (E / 20) in `norm`. A part cached for the same scene at a tolerance at
/// least as tight is read instead (so is the image plane's).
std::optional<BudgetPart> measureShadowPart(const StudySpec& pilot, double tolerance, ErrorNorm norm,
                                            const std::function<void(const std::string&)>& status);

/// The image-plane part of `spec`'s scene at the full frame `frame` (spec.settings, threads,
/// repeat; its cache in spec.outputDir): errors on `pixels` random pixels, times on
/// `timingTiles` random 8 x 8 tiles, both seeded.
BudgetPart measureImagePlanePart(const StudySpec& spec, IVec2 frame, double tolerance, ErrorNorm norm,
                                 const std::function<void(const std::string&)>& status, int pixels = 4800,
                                 int timingTiles = 64);

/// The cheapest combination of a ray pilot row and one option of every part whose summed error
/// in `norm` is within E / margin, by predicted frame time: the row's pilot time x
/// `frameScale` (frame pixels / pilot pixels) x each part's time relative to its baseline, plus
/// the parts' setup. Without parts, the cheapest row within E / margin (chooseSettings).
/// Throws SceneError when no combination is within it, naming the least error reachable.
ErrorChoice chooseWithBudget(const ParetoOutcome& rays, const std::vector<BudgetPart>& parts, double maxError,
                             ErrorNorm norm, double frameScale);

}  // namespace mfrt::tools
