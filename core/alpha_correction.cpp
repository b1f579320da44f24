// Stable evaluation of eq. (21) and (26). Both are written in terms of l = ln t = log1p(-a), so that
// f_m = -expm1(m l) never cancels and g_m = m E(m l) l/(-a), with E(x) = expm1(x)/x, keeps its
// relative precision when a is denormal or m l underflows (the quotient f_m/a would not).
#include "core/alpha_correction.h"

#include <cmath>
#include <limits>

namespace mfrt::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// eq. (21) from l = ln t <= 0: the "no-op" cases are those where m l would be 0 or 0 * inf.
double fFromLog(double logT, double m) {
  if (!(m > 0.0) || !(logT < 0.0)) return 0.0;  // also rejects NaN m and NaN logT
  return -std::expm1(m * logT);
}

/// E(x) = expm1(x)/x with E(0) = 1; accurate to a few ulp for |x| < 1, also for denormal x.
double expm1Ratio(double x) { return x == 0.0 ? 1.0 : std::expm1(x) / x; }

/// eq. (26) from a consistent pair (logT = ln(1 - a), a), a in [0, 1].
double gFromLog(double logT, double a, double m) {
  if (!(m > 0.0)) return 0.0;  // g_0 = 0: a rate of 0 removes the sample
  if (!(a > 0.0)) return m;    // lim_{a->0} f_m(a)/a = m
  const double x = m * logT;
  // |x| < 1: f_m/a would lose precision once f_m is denormal or m l underflows to 0;
  // f_m/a = m E(x) (l/(-a)) keeps every factor normal and near 1 (l/(-a) -> 1 as a -> 0).
  if (x > -1.0) return m * expm1Ratio(x) * (logT / -a);
  // |x| >= 1: f_m is in [1 - 1/e, 1] and exact, so the plain quotient is exact to 1 ulp; this
  // branch also takes a = 1, where l = -inf and the product form would be 0 * inf.
  return -std::expm1(x) / a;
}

}  // namespace

double alphaCorrect(double a, double m) {
  if (!(a > 0.0)) return 0.0;  // a <= 0 or NaN: transparent
  return fFromLog(a >= 1.0 ? -kInf : std::log1p(-a), m);
}

double alphaCorrectFromT(double t, double m) {
  if (!(t < 1.0)) return 0.0;  // t >= 1 or NaN: transparent
  return fFromLog(t > 0.0 ? std::log(t) : -kInf, m);
}

double alphaCorrectFromLogT(double logT, double m) { return fFromLog(logT, m); }

double gm(double a, double m) {
  if (!(a > 0.0)) return gFromLog(0.0, 0.0, m);
  if (a >= 1.0) return gFromLog(-kInf, 1.0, m);
  return gFromLog(std::log1p(-a), a, m);
}

double gmFromT(double t, double m) {
  if (!(t < 1.0)) return gFromLog(0.0, 0.0, m);
  if (!(t > 0.0)) return gFromLog(-kInf, 1.0, m);
  return gFromLog(std::log(t), 1.0 - t, m);  // 1 - t is exact for t >= 1/2 (Sterbenz)
}

double gmFromLogT(double logT, double m) {
  if (!(logT < 0.0)) return gFromLog(0.0, 0.0, m);
  return gFromLog(logT, -std::expm1(logT), m);
}

// Float overloads: one rounding at the end, so float results are correctly rounded up to the
// double error, and denormal float inputs are normal doubles.
float alphaCorrect(float a, float m) { return static_cast<float>(alphaCorrect(double(a), double(m))); }
float alphaCorrectFromT(float t, float m) {
  return static_cast<float>(alphaCorrectFromT(double(t), double(m)));
}
float alphaCorrectFromLogT(float logT, float m) {
  return static_cast<float>(alphaCorrectFromLogT(double(logT), double(m)));
}
float gm(float a, float m) { return static_cast<float>(gm(double(a), double(m))); }
float gmFromT(float t, float m) { return static_cast<float>(gmFromT(double(t), double(m))); }
float gmFromLogT(float logT, float m) {
  return static_cast<float>(gmFromLogT(double(logT), double(m)));
}

}  // namespace mfrt::core
