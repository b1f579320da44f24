// Alpha correction, eq. (21), and the matching rescale of opacity-weighted colour, eq. (26-27),
// in forms that stay exact at the ends of their range: opacity 0 and denormal, opacity 1,
// rates m from 1e-6 to 1e6 and m = 0. Everything goes through log1p/expm1 of ln t, so callers
// close to a = 1 pass the transparency t (or ln t) rather than a rounded 1 - t.
// Float overloads compute in double and round once, so float is never less exact than its ulp.
#pragma once

namespace mfrt::core {

/// eq. (21): f_m(a) = 1 - (1 - a)^m for opacity a in [0, 1] and rate m >= 0 (dimensionless).
/// a is clamped to [0, 1], NaN a counts as transparent, m <= 0 or NaN gives 0 (no-op).
double alphaCorrect(double a, double m);
float alphaCorrect(float a, float m);

/// eq. (21) from transparency t = 1 - a in [0, 1]: f_m = 1 - t^m; exact for t near 0.
double alphaCorrectFromT(double t, double m);
float alphaCorrectFromT(float t, float m);

/// eq. (21) from lnT = ln t <= 0 (may be -inf): f_m = -expm1(m lnT).
double alphaCorrectFromLogT(double logT, double m);
float alphaCorrectFromLogT(float logT, float m);

/// eq. (26): g_m(a) = f_m(a) / a, with its limits: g_m(0) = m, g_m(1) = 1 (m > 0), g_0 = 0.
double gm(double a, double m);
float gm(float a, float m);

/// eq. (26) from transparency t = 1 - a in [0, 1].
double gmFromT(double t, double m);
float gmFromT(float t, float m);

/// eq. (26) from lnT = ln t <= 0 (may be -inf).
double gmFromLogT(double logT, double m);
float gmFromLogT(float logT, float m);

}  // namespace mfrt::core
