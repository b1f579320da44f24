// Supersampling within one cell (section 5): N equally spaced samples between two voxels, each
// linearly interpolated and alpha-corrected with m = 1/N. These closed forms of eq. (23), (24) and
// (28) check Theorem 2 and the compositor, and feed `mfrt study --cell-table`.
// Parametrisation as in the paper: sample k = 1..N has weight k/(N+1) on voxel 1, so k = 1, the
// front sample of eq. (28), lies nearest voxel 2; callers pass the voxel the ray enters as voxel 2.
#pragma once

#include "core/math.h"

namespace mfrt::core {

/// Interpolated transparency t(k, N) = k/(N+1) t1 + (1 - k/(N+1)) t2 of sample k in 1..N (eq. 23).
double cellSampleTransparency(double t1, double t2, int k, int n);

/// eq. (23): T_cell(N) = prod_k t(k, N)^(1/N), in log space; t1, t2 in [0, 1]; 1 for n < 1.
double cellTransparency(double t1, double t2, int n);

/// eq. (24) left side: (1/N) sum_k t(k, N), which the paper shows equals (t1 + t2)/2.
double cellMeanTransparency(double t1, double t2, int n);

/// eq. (28): premultiplied colour of the cell from voxel values (c~_i = c_i a_i, a_i), with
/// (c~, a) interpolated linearly and rescaled by g_{1/N}; 0 for n < 1.
DVec3 cellColor(const DVec3& premultiplied1, double a1, const DVec3& premultiplied2, double a2,
                int n);

}  // namespace mfrt::core
