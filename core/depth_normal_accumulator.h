// The depth and normal AOVs of one ray (docs/scene-format.md, `output.aovs`). Each thing the
// ray sees -- a step of volume, a surface -- adds its contribution w = T a (the transparency
// in front of it times its own opacity: the weight eq. (3) gives its colour) at its distance t
// with its unit normal n; depth = sum w t / sum w and normal = sum w n / |sum w n|. An opaque
// surface in front of everything gives exactly its own distance and normal.
#pragma once

#include <cmath>
#include <limits>

#include "core/math.h"

namespace mfrt::core {

/// Where the contribution of a step of uniform extinction kappa and length D lies, as a
/// fraction of D from its front: the centroid of kappa e^{-kappa s} over [0, D], which with
/// x = kappa D is m(x) = 1/x - 1/(e^x - 1) (1/2 for a transparent step, 0 for an opaque one).
inline double uniformStepCentroid(double x) {
  if (!(x > 0.0)) return 0.5;
  if (std::isinf(x)) return 0.0;
  // Below 1e-3 the two terms cancel to 1/2 - x/12 (next term x^3/720 < 2e-12).
  if (x < 1e-3) return 0.5 - x / 12.0;
  return 1.0 / x - 1.0 / std::expm1(x);
}

/// Sums of sum w, sum w t and sum w n along one ray, front to back. A value type: one per ray.
class DepthNormalAccumulator {
 public:
  /// Adds a contribution of weight `weight` >= 0 at distance `t` with unit normal `normal`
  /// (a zero normal adds to the depth only).
  void add(double weight, double t, const DVec3& normal) {
    if (!(weight > 0.0)) return;
    m_weight += weight;
    m_weightedDepth += weight * t;
    m_weightedNormal += weight * normal;
  }

  /// Adds the step [front, front + length] of uniform extinction `kappa` (per world unit)
  /// behind transparency `transparency`: weight T (1 - e^{-kappa D}), at the step's centroid
  /// (uniformStepCentroid), exact for a piecewise-uniform medium. Returns the step's
  /// transparency e^{-kappa D}.
  double addUniformStep(double transparency, double front, double length, double kappa,
                        const DVec3& normal) {
    if (!(kappa > 0.0) || !(length > 0.0)) return 1.0;
    const double x = kappa * length;
    add(transparency * -std::expm1(-x), front + length * uniformStepCentroid(x), normal);
    return std::exp(-x);
  }

  /// sum w t / sum w, world units; +inf where the ray saw nothing (sum w = 0).
  double depth() const {
    return m_weight > 0.0 ? m_weightedDepth / m_weight : std::numeric_limits<double>::infinity();
  }
  /// sum w n normalised; zero where the normals cancel or none was added.
  DVec3 normal() const {
    const double n = glm::length(m_weightedNormal);
    return n > 0.0 && std::isfinite(n) ? m_weightedNormal / n : DVec3(0.0);
  }
  /// sum w, the opacity the contributions add up to.
  double weight() const { return m_weight; }

 private:
  double m_weight = 0.0;
  double m_weightedDepth = 0.0;
  DVec3 m_weightedNormal{0.0};
};

}  // namespace mfrt::core
