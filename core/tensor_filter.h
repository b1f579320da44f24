// The single-ray tensor filter of section 6, eq. (29): the Gaussian-weighted average over a
// tubular neighbourhood N(r) of rays, from the transverse gradient g = <grad ln t> and Hessian
// M = <d_i d_j ln t> integrated along the one ray r, plus its colour counterpart
// (docs/tensor_filter.md). Everything is in the bundle's 2D transverse coordinate w, the offset
// of a neighbour ray: the renderer uses image-plane pixel offsets (core/tensor_stencil.h, any
// camera); sigma, the stencil spacing h and the derivatives g, M share that unit. Evaluated in
// the log domain through a Cholesky factor of B = I - sigma^2 M; where the expansion breaks
// down (B not positive definite, T(r) = 0, non-finite input) a fallback is reported and the
// caller traces rays.
#pragma once

#include <cstdint>
#include <limits>

#include "core/front_to_back.h"
#include "core/math.h"
#include "core/optical_sample.h"

namespace mfrt::core {

using DVec2 = glm::dvec2;

/// No bound on the eq. (29) correction.
constexpr double kNoCorrectionLimit = std::numeric_limits<double>::infinity();

/// Symmetric 2x2 matrix in the transverse coordinate w.
struct Sym2 {
  double xx = 0.0, xy = 0.0, yy = 0.0;
  Sym2& operator+=(const Sym2& o) { xx += o.xx; xy += o.xy; yy += o.yy; return *this; }
};

/// Second-order transverse jet of a scalar: value, gradient, Hessian (per unit of w^k).
struct ScalarJet {
  double value = 0.0;
  DVec2 gradient{0.0};
  Sym2 hessian;
};

/// Second-order transverse jet of an RGB quantity (each channel a ScalarJet).
struct ColorJet {
  DVec3 value{0.0};
  DVec3 du{0.0}, dv{0.0};              ///< gradient along u, v
  DVec3 duu{0.0}, duv{0.0}, dvv{0.0};  ///< Hessian
};

/// Stencil layout for the central differences: index 3 * (j + 1) + (i + 1) holds the value at
/// transverse offset w = (i h, j h), i, j in {-1, 0, 1}; index 4 is the ray itself. 1 + 4 + 4 points:
/// centre, the axial pairs (gradient, d_uu, d_vv) and the diagonals (d_uv).
constexpr int kStencilSize = 9;
constexpr int stencilIndex(int i, int j) { return 3 * (j + 1) + (i + 1); }

/// Central-difference jet (O(h^2), exact for quadratics) of stencil values `f`, spacing `h` > 0.
ScalarJet jetFromStencil(const double* f, double h);
ColorJet colorJetFromStencil(const DVec3* f, double h);

/// Why eq. (29) was not used (the caller falls back to explicit rays).
enum class TensorFallback : std::uint8_t {
  None,
  NotPositiveDefinite,  ///< I - sigma^2 M has an eigenvalue <= 0: the Gaussian integral diverges
  Opaque,               ///< T(r) = 0 (ln t = -inf): the neighbours' T is not a multiple of it
  NonFinite,            ///< NaN / inf in g, M or sigma
  LargeCorrection,      ///< |ln(T(N)/T(r))| above the caller's validity limit
};

/// Result of eq. (29). The tilted Gaussian q(w) ~ p(w) exp(g.w + w^T M w / 2) has mean
/// `mean` = (I/sigma^2 - M)^-1 g and covariance `covariance` = (I/sigma^2 - M)^-1 (units of w);
/// the colour counterpart takes expectations under q.
struct TensorTransparency {
  double transparency = 1.0;     ///< T(N(r)) in [0, 1]; T(r) on fallback
  double logCorrection = 0.0;    ///< ln(T(N)/T(r)) before clamping
  TensorFallback fallback = TensorFallback::None;
  bool clamped = false;          ///< the second-order T(N) exceeded 1 and was set to 1
  DVec2 mean{0.0};
  Sym2 covariance;
};

/// Eq. (29) for a Gaussian bundle of standard deviation `sigma` (units of w, as g and M):
/// T(N) = T det(I - sigma^2 M)^(-1/2) exp(g^T (I/sigma^2 - M)^(-1) g / 2). `transparency` and
/// `logTransparency` are T(r) and ln T(r) of the ray; sigma = 0, or g = 0 and M = 0, return
/// `transparency` exactly. `maxLogCorrection` (> 0) bounds |ln(T(N)/T(r))| before a fallback.
TensorTransparency tensorTransparency(double transparency, double logTransparency, const DVec2& g,
                                      const Sym2& M, double sigma,
                                      double maxLogCorrection = kNoCorrectionLimit);

/// E_q[f] for the second-order jet `f` of an RGB quantity under the tilted Gaussian of `tt`:
/// f + grad f . mu + (mu^T H mu + tr(H Sigma)) / 2 (exact for quadratic f).
DVec3 tiltedExpectation(const ColorJet& f, const TensorTransparency& tt);

/// Accumulates one ray front to back together with the tensor filter of its neighbourhood:
/// per segment, the central composite (identical to FrontToBack::composite), and
/// C(N) += T(N)_before E_q[E] with E = c_eff (1 - t^m) the segment's premultiplied colour,
/// then g += grad ln t^m, M += Hess ln t^m (docs/tensor_filter.md). One per ray; not thread-safe.
class TensorCompositor {
 public:
  /// `sigma`: bundle width, units of w (>= 0); `maxLogCorrection` as for tensorTransparency.
  explicit TensorCompositor(double sigma, double maxLogCorrection = kNoCorrectionLimit)
      : m_sigma(sigma), m_maxLogCorrection(maxLogCorrection) {}

  /// Composites a segment of `length` (world units along the ray) whose 9 stencil samples
  /// (stencilIndex layout, spacing `h` in units of w, centre = the ray's sample) are `stencil`.
  void composite(const OpticalSample* stencil, double length, double h);
  /// The same from jets: `logT` of ln t^m and `emission` of c_eff (1 - t^m), and the central
  /// sample for the exact central composite.
  void compositeJets(const OpticalSample& centre, double length, const ScalarJet& logT,
                     const ColorJet& emission);

  /// The central ray alone (exactly what FrontToBack would hold).
  const FrontToBack& ray() const { return m_ray; }
  /// T(N(r)) of everything composited so far, in [0, 1] (T(r) after a fallback).
  TensorTransparency neighbourhoodTransparency() const;
  /// C(N(r)), premultiplied, each channel >= 0 (C(r) after a fallback).
  DVec3 neighbourhoodColor() const;
  /// First reason eq. (29) could not be used anywhere along the ray; None if it held.
  TensorFallback fallback() const { return m_fallback; }
  /// T(N) or a colour channel had to be clamped to its range somewhere along the ray.
  bool clamped() const;
  const DVec2& gradient() const { return m_g; }  ///< <grad ln t>, per unit of w
  const Sym2& hessian() const { return m_M; }    ///< <d_i d_j ln t>, per unit of w^2

 private:
  double m_sigma;
  double m_maxLogCorrection;
  FrontToBack m_ray;
  DVec2 m_g{0.0};
  Sym2 m_M;
  DVec3 m_colorN{0.0};
  bool m_uniform = true;  ///< no transverse variation met yet (C(N) is then C(r), bit for bit)
  TensorFallback m_fallback = TensorFallback::None;
  bool m_clamped = false;
};

}  // namespace mfrt::core
