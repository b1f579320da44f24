// Reference integrator for the continuum limit of eq. (18), for tests and studies, not rendering:
// the fixed-step marcher (no adaptivity, no early termination) with the step halved until T and
// C stop changing. It converges to T = exp(int ln t dtau) with ln t per unit length = -kappa,
// eq. (18), and C = int c_eff kappa T dtau; not to the "usual" limit exp(-int a dtau) of eq. (19).
// The two agree only to first order in a (ln(1 - a) = -a - a^2/2 - ...); eq. (18) reaches T = 0
// where a = 1 (kappa = inf), eq. (19) never does, so eq. (18) is the limit the discrete eq. (16-17) has.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/front_to_back.h"
#include "core/interval.h"
#include "core/math.h"
#include "core/ray_marcher.h"

namespace mfrt::core {

/// Result of integrateContinuum: the finest level's T and C, and how it got there.
struct ContinuumResult {
  double transparency = 1.0;  ///< T of eq. (18) over the interval
  DVec3 color{0.0};           ///< premultiplied C over the interval
  double step = 0.0;          ///< finest step used, world units
  int levels = 0;             ///< halvings performed after the initial step
  bool converged = false;     ///< max(|dT|, |dC|) between the last two levels < tolerance
};

/// Continuum limit, eq. (18), of `sampleAt` (OpticalSample(double t)) over `interval`, world units:
/// halve `initialStep` up to `maxLevels` times until two successive changes are < `tolerance`
/// and at least `minLevels` halvings are done. One small change is not enough: a coarse grid can
/// miss a thin feature at two levels in a row and agree with itself (seen on sharp box edges).
template <class Sampler>
ContinuumResult integrateContinuum(const Interval& interval, Sampler&& sampleAt,
                                   double initialStep, double tolerance = 1e-6,
                                   int maxLevels = 16, int minLevels = 2) {
  MarchSettings settings;
  settings.phaseOrigin = interval.tNear;  // every level's grid contains the previous one
  settings.maxSubdivisionDepth = 0;
  settings.terminationTransparency = 0.0;
  settings.maxSamplesPerRay = std::numeric_limits<std::int64_t>::max();

  auto run = [&](double step) {
    settings.step = step;
    FrontToBack acc;
    RayCounters counters;
    march(interval, settings, sampleAt, acc, counters);
    return acc;
  };

  ContinuumResult result;
  result.step = initialStep;
  FrontToBack previous = run(initialStep);
  int smallChanges = 0;
  for (int level = 1; level <= maxLevels; ++level) {
    const double step = initialStep / std::ldexp(1.0, level);
    const FrontToBack current = run(step);
    const DVec3 dc = glm::abs(current.color() - previous.color());
    const double change = std::max({std::abs(current.transparency() - previous.transparency()),
                                    dc.x, dc.y, dc.z});
    previous = current;
    result.step = step;
    result.levels = level;
    smallChanges = change < tolerance ? smallChanges + 1 : 0;
    if (smallChanges >= 2 && level >= minLevels) {
      result.converged = true;
      break;
    }
  }
  result.transparency = previous.transparency();
  result.color = previous.color();
  return result;
}

}  // namespace mfrt::core
