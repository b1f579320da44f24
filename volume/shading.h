// Normal-weighted modulation of colour and opacity, paper section 4, eq. (14-15): lighting
// written in terms of the interpolated opacity-weighted colour <c~> and opacity <a>, so it
// applies unchanged after any classification order. The normal is n = -grad v of a chosen
// field; each term (opacity, emissive, diffuse, specular) has a G switch, G(x, true) =
// const x, G(x, false) = 1. Header-only and pure: the integrator inlines it in the lit kernel.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "core/light.h"
#include "core/math.h"

namespace mfrt::volume {

/// G(x, b) of section 4: const * x when enabled, else 1.
struct NwmTerm {
  bool enabled = false;
  double constant = 1.0;  ///< per (field value per world unit)^-1
  double operator()(double n) const { return enabled ? constant * n : 1.0; }
};

/// How the normal is obtained from the gradient field.
enum class GradientMethod {
  /// Exact gradient of the trilinear interpolant (8 voxel reads): discontinuous at every
  /// cell face, which shows as slice-aligned stripes where voxels are far from cubic.
  Analytic,
  /// (v(p + e_k) - v(p - e_k)) / 2 per index axis of the interpolant (48 reads). With e one
  /// voxel this equals the trilinear interpolation of the voxels' central differences
  /// (interpolation commutes with whole-voxel shifts), so it is continuous across faces.
  CentralDifference,
  /// CentralDifference on anisotropic voxels, Analytic on cubic ones (resolveGradientMethod).
  Auto,
};

/// Voxel edges differing by more than this factor make Auto pick CentralDifference.
constexpr double kAnisotropicVoxelRatio = 1.01;

/// The method `m` stands for on voxels with world edge lengths (a, b, c): Auto resolved.
inline GradientMethod resolveGradientMethod(GradientMethod m, double a, double b, double c) {
  if (m != GradientMethod::Auto) return m;
  const double lo = std::min({a, b, c}), hi = std::max({a, b, c});
  return hi > kAnisotropicVoxelRatio * lo ? GradientMethod::CentralDifference : GradientMethod::Analytic;
}

/// NWM constants of eq. (14-15). The identity (all G off, kEmissive = 1, kDiffuse =
/// kSpecular = 0) leaves every sample unchanged, bit for bit.
struct NwmSettings {
  int gradientField = 0;  ///< index of the Volume field whose gradient gives the normal
  GradientMethod gradient = GradientMethod::Auto;
  NwmTerm opacity, emissive, diffuse, specular;  ///< G1..G4
  double kEmissive = 0.3;   ///< kappa_emiss
  double kDiffuse = 0.7;    ///< kappa_diff
  double kSpecular = 0.2;   ///< kappa_spec
  DVec3 specularColor{1.0}; ///< c_spec, rgb
  double shininess = 32.0;  ///< Blinn-Phong exponent
  bool twoSided = false;    ///< light both orientations of the normal (|n.L|)
  /// Isotropic single scattering: the diffuse term takes all light arriving, whatever the
  /// normal (I_d = sum L), and there is no specular term. For fog-like media, and the optical
  /// model of OpenVDB's vdb_render (albedo x light x shadow transmittance).
  bool isotropic = false;
};

/// Eq. (14-15) on one sample. `gradient` = grad v in world space (per world unit),
/// `toEye` unit world vector towards the viewer, `lights` the lights at this point.
/// Updates `premultiplied` (<c~>) and `alpha` (<a>) in place; alpha stays in [0, 1].
inline void normalWeightedModulation(const NwmSettings& s, const DVec3& gradient,
                                     const DVec3& toEye, const core::LightSample* lights,
                                     std::size_t lightCount, DVec3& premultiplied,
                                     double& alpha) {
  const DVec3 normal = -gradient;  // n = -grad v
  const double n = glm::length(normal);
  DVec3 diffuse(0.0), specular(0.0);  // I_d[n^], I_s[n^]
  if (s.isotropic) {
    for (std::size_t i = 0; i < lightCount; ++i) diffuse += lights[i].radiance;
  } else if (n > 0.0 && std::isfinite(n)) {
    const DVec3 nHat = normal / n;
    for (std::size_t i = 0; i < lightCount; ++i) {
      const core::LightSample& l = lights[i];
      double cosine = glm::dot(nHat, l.toLight);
      DVec3 facing = nHat;
      if (s.twoSided && cosine < 0.0) {
        cosine = -cosine;
        facing = -nHat;
      }
      if (!(cosine > 0.0)) continue;
      diffuse += l.radiance * cosine;
      const DVec3 h = l.toLight + toEye;
      const double hl = glm::length(h);
      if (hl > 0.0) {
        const double ch = glm::dot(facing, h / hl);
        if (ch > 0.0) specular += l.radiance * std::pow(ch, s.shininess);
      }
    }
  }
  const double a = alpha;
  alpha = std::min(1.0, s.opacity(n) * a);  // eq. (14)
  // eq. (15)
  premultiplied = (s.kEmissive * s.emissive(n) + s.kDiffuse * s.diffuse(n) * diffuse) * premultiplied +
                  (s.kSpecular * s.specular(n) * a) * specular * s.specularColor;
}

/// Light reaching world point `p` from light `light` (0..1 per light: surfaces and volume
/// in between). One instance per thread; implemented by the renderer (Embree occlusion +
/// volume transmittance, or a precomputed shadow field). A virtual call per light per
/// shaded sample: the query behind it (a shadow ray) costs orders of magnitude more.
class LightVisibility {
 public:
  virtual ~LightVisibility() = default;
  /// Transparency in [0, 1] between `p` and the light, `toLight` unit, `distance` world
  /// (+inf for directional lights).
  virtual double visibility(const DVec3& p, std::size_t light, const DVec3& toLight,
                            double distance) = 0;
};

/// What the lit kernel needs; shared read-only except `visibility` (per thread).
struct VolumeLighting {
  NwmSettings nwm;
  const core::Light* lights = nullptr;
  std::size_t lightCount = 0;
  LightVisibility* visibility = nullptr;  ///< null: unshadowed
};

}  // namespace mfrt::volume
