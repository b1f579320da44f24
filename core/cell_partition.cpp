// Closed forms of section 5's cell supersampling. Products of transparencies are summed as logs,
// so T_cell stays exact when some t(k, N) are tiny and is exactly 0 when one is 0.
#include "core/cell_partition.h"

#include <cmath>
#include <limits>

#include "core/alpha_correction.h"

namespace mfrt::core {
namespace {

/// Weight k/(N+1) of voxel 1 at sample k (eq. 23).
double weight(int k, int n) { return double(k) / double(n + 1); }

/// ln t, with ln 0 = -inf so that one opaque sample makes the product exactly 0.
double logOf(double t) {
  return t > 0.0 ? std::log(t) : -std::numeric_limits<double>::infinity();
}

}  // namespace

double cellSampleTransparency(double t1, double t2, int k, int n) {
  const double w = weight(k, n);
  return w * t1 + (1.0 - w) * t2;
}

double cellTransparency(double t1, double t2, int n) {
  if (n < 1) return 1.0;
  double logT = 0.0;
  for (int k = 1; k <= n; ++k) logT += logOf(cellSampleTransparency(t1, t2, k, n));
  return std::exp(logT / n);  // eq. (23): prod t(k,N)^(1/N) = exp((1/N) sum ln t(k,N))
}

double cellMeanTransparency(double t1, double t2, int n) {
  if (n < 1) return 0.5 * (t1 + t2);
  double sum = 0.0;
  for (int k = 1; k <= n; ++k) sum += cellSampleTransparency(t1, t2, k, n);
  return sum / n;
}

DVec3 cellColor(const DVec3& premultiplied1, double a1, const DVec3& premultiplied2, double a2,
                int n) {
  DVec3 color(0.0);
  if (n < 1) return color;
  const double m = 1.0 / n;  // each of N samples spans 1/N of the cell
  const double t1 = 1.0 - a1;
  const double t2 = 1.0 - a2;
  double logT = 0.0;  // ln prod_{l<k} t(l, N)^(1/N)
  for (int k = 1; k <= n; ++k) {
    const double w = weight(k, n);
    const DVec3 premultiplied = w * premultiplied1 + (1.0 - w) * premultiplied2;
    const double t = cellSampleTransparency(t1, t2, k, n);  // = 1 - a(k, N), interpolated alike
    // eq. (28): c~(k,N) g_m(a(k,N)) prod_{l<k} t(l,N)^(1/N); g from t keeps a near 1 exact.
    color += premultiplied * (gmFromT(t, m) * std::exp(logT));
    logT += m * logOf(t);
  }
  return color;
}

}  // namespace mfrt::core
