// Eq. (29) in the log domain and its colour counterpart; see tensor_filter.h and
// docs/tensor_filter.md for the derivation.
#include "core/tensor_filter.h"

#include <algorithm>
#include <cmath>

namespace mfrt::core {
namespace {

bool finite(const DVec2& g) { return std::isfinite(g.x) && std::isfinite(g.y); }
bool finite(const Sym2& m) {
  return std::isfinite(m.xx) && std::isfinite(m.xy) && std::isfinite(m.yy);
}

template <class T>
void centralDifferences(const T* f, double h, T& value, T& du, T& dv, T& duu, T& duv, T& dvv) {
  const T c = f[stencilIndex(0, 0)];
  const T xp = f[stencilIndex(1, 0)], xm = f[stencilIndex(-1, 0)];
  const T yp = f[stencilIndex(0, 1)], ym = f[stencilIndex(0, -1)];
  const T pp = f[stencilIndex(1, 1)], pm = f[stencilIndex(1, -1)];
  const T mp = f[stencilIndex(-1, 1)], mm = f[stencilIndex(-1, -1)];
  const double inv2h = 0.5 / h, invh2 = 1.0 / (h * h);
  value = c;
  du = (xp - xm) * inv2h;
  dv = (yp - ym) * inv2h;
  duu = (xp - 2.0 * c + xm) * invh2;
  dvv = (yp - 2.0 * c + ym) * invh2;
  duv = (pp - pm - mp + mm) * (0.25 * invh2);
}

}  // namespace

ScalarJet jetFromStencil(const double* f, double h) {
  ScalarJet j;
  centralDifferences(f, h, j.value, j.gradient.x, j.gradient.y, j.hessian.xx, j.hessian.xy,
                     j.hessian.yy);
  return j;
}

ColorJet colorJetFromStencil(const DVec3* f, double h) {
  ColorJet j;
  centralDifferences(f, h, j.value, j.du, j.dv, j.duu, j.duv, j.dvv);
  return j;
}

TensorTransparency tensorTransparency(double transparency, double logTransparency, const DVec2& g,
                                      const Sym2& M, double sigma, double maxLogCorrection) {
  TensorTransparency r;
  r.transparency = std::clamp(transparency, 0.0, 1.0);
  if (!(sigma >= 0.0) || !std::isfinite(sigma) || !finite(g) || !finite(M)) {
    r.fallback = TensorFallback::NonFinite;
    return r;
  }
  if (sigma == 0.0) return r;
  if (g == DVec2(0.0) && M.xx == 0.0 && M.xy == 0.0 && M.yy == 0.0) {
    r.covariance = Sym2{sigma * sigma, 0.0, sigma * sigma};  // q = p itself
    return r;  // the sanity check of section 6: T(N) = T(r), exactly
  }
  if (!(logTransparency > -kNoCorrectionLimit)) {  // -inf (opaque) or NaN
    r.fallback = TensorFallback::Opaque;
    return r;
  }
  // B = I - sigma^2 M = L L^T (Cholesky). ln det B = ln b11 + ln d with d = b22 - b12^2 / b11,
  // both through log1p so that sigma^2 M far below 1 keeps its digits.
  const double s2 = sigma * sigma;
  const double e11 = -s2 * M.xx;  // b11 - 1
  const double b12 = -s2 * M.xy;
  const double b11 = 1.0 + e11;
  if (!(b11 > 0.0)) {
    r.fallback = TensorFallback::NotPositiveDefinite;
    return r;
  }
  const double e22 = -s2 * M.yy - b12 * b12 / b11;  // d - 1
  const double d = 1.0 + e22;
  if (!(d > 0.0) || !std::isfinite(e22)) {
    r.fallback = TensorFallback::NotPositiveDefinite;
    return r;
  }
  const double logDetB = std::log1p(e11) + std::log1p(e22);
  // g^T B^-1 g = |L^-1 g|^2 by forward substitution.
  const double l11 = std::sqrt(b11), l21 = b12 / l11, l22 = std::sqrt(d);
  const double y1 = g.x / l11;
  const double y2 = (g.y - l21 * y1) / l22;
  // eq. (29): ln(T(N)/T) = -ln det(B)/2 + g^T (I/sigma^2 - M)^-1 g / 2, (I/s^2 - M)^-1 = s^2 B^-1
  const double logCorrection = -0.5 * logDetB + 0.5 * s2 * (y1 * y1 + y2 * y2);
  r.logCorrection = logCorrection;
  if (!std::isfinite(logCorrection)) {
    r.fallback = TensorFallback::NonFinite;
    return r;
  }
  if (std::abs(logCorrection) > maxLogCorrection) {
    r.fallback = TensorFallback::LargeCorrection;
    return r;
  }
  // Tilted Gaussian: covariance s^2 B^-1, mean s^2 B^-1 g; det B = b11 d.
  const double detB = b11 * d;
  const double inv = s2 / detB;
  r.covariance = Sym2{(1.0 - s2 * M.yy) * inv, -b12 * inv, b11 * inv};
  r.mean = DVec2(r.covariance.xx * g.x + r.covariance.xy * g.y,
                 r.covariance.xy * g.x + r.covariance.yy * g.y);
  // T exp(c) is accurate while T is normal; below that the sum of logs keeps the digits.
  const double logTN = logTransparency + logCorrection;
  double tn = transparency >= 1e-300 ? transparency * std::exp(logCorrection) : std::exp(logTN);
  if (!(tn <= 1.0)) {  // the quadratic exponent can exceed 0 though every neighbour has T <= 1
    tn = 1.0;
    r.clamped = true;
  }
  r.transparency = std::max(tn, 0.0);
  return r;
}

DVec3 tiltedExpectation(const ColorJet& f, const TensorTransparency& tt) {
  const DVec2& m = tt.mean;
  const Sym2& S = tt.covariance;
  // E_q[w^T H w] = mu^T H mu + tr(H Sigma), per channel.
  const DVec3 second = f.duu * (m.x * m.x + S.xx) + 2.0 * f.duv * (m.x * m.y + S.xy) +
                       f.dvv * (m.y * m.y + S.yy);
  return f.value + f.du * m.x + f.dv * m.y + 0.5 * second;
}

void TensorCompositor::composite(const OpticalSample* stencil, double length, double h) {
  if (!(length > 0.0)) return;
  double logT[kStencilSize];
  DVec3 emission[kStencilSize];
  for (int k = 0; k < kStencilSize; ++k) {
    const double x = -stencil[k].extinction * length;  // ln t^m; -inf when opaque
    logT[k] = x;
    // Premultiplied segment colour, as FrontToBack: c (1 - t^m); NaN extinction is transparent.
    const double a = x < 0.0 ? -std::expm1(x) : 0.0;
    emission[k] = DVec3(stencil[k].color) * a;
  }
  compositeJets(stencil[stencilIndex(0, 0)], length, jetFromStencil(logT, h),
                colorJetFromStencil(emission, h));
}

void TensorCompositor::compositeJets(const OpticalSample& centre, double length,
                                     const ScalarJet& logT, const ColorJet& emission) {
  if (!(length > 0.0)) return;
  const bool uniform = logT.gradient == DVec2(0.0) && logT.hessian.xx == 0.0 &&
                       logT.hessian.xy == 0.0 && logT.hessian.yy == 0.0 &&
                       emission.du == DVec3(0.0) && emission.dv == DVec3(0.0) &&
                       emission.duu == DVec3(0.0) && emission.duv == DVec3(0.0) &&
                       emission.dvv == DVec3(0.0);
  if (m_uniform && uniform) {  // every neighbour equals the ray so far: C(N) = C(r) exactly
    m_ray.composite(centre, length);
    return;
  }
  if (m_uniform) {
    m_uniform = false;
    m_colorN = m_ray.color();
  }
  if (m_fallback == TensorFallback::None) {
    // C(N) += T(N) before the segment times the tilted expectation of its emission.
    const TensorTransparency tt = neighbourhoodTransparency();
    if (tt.fallback != TensorFallback::None) {
      m_fallback = tt.fallback;
    } else {
      m_clamped |= tt.clamped;
      const DVec3 e = tiltedExpectation(emission, tt);
      if (!std::isfinite(e.x) || !std::isfinite(e.y) || !std::isfinite(e.z))
        m_fallback = TensorFallback::NonFinite;
      m_colorN += tt.transparency * e;
      m_g += logT.gradient;
      m_M += logT.hessian;
    }
  }
  m_ray.composite(centre, length);
}

TensorTransparency TensorCompositor::neighbourhoodTransparency() const {
  if (m_fallback != TensorFallback::None) {
    TensorTransparency r;
    r.transparency = m_ray.transparency();
    r.fallback = m_fallback;
    return r;
  }
  return tensorTransparency(m_ray.transparency(), m_ray.logTransparency(), m_g, m_M, m_sigma,
                            m_maxLogCorrection);
}

bool TensorCompositor::clamped() const {
  return m_clamped || m_colorN.x < 0.0 || m_colorN.y < 0.0 || m_colorN.z < 0.0;
}

DVec3 TensorCompositor::neighbourhoodColor() const {
  if (m_uniform || m_fallback != TensorFallback::None) return m_ray.color();
  return glm::max(m_colorN, DVec3(0.0));
}

}  // namespace mfrt::core
