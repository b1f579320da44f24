// Neighbour rays of the tensor filter; see tensor_stencil.h.
#include "core/tensor_stencil.h"

namespace mfrt::core {

TensorStencil tensorStencil(const Camera& camera, double x, double y, double h) {
  TensorStencil s;
  s.h = h;
  // Offsets are exact multiples i h added to x: the centre (i = j = 0) is generateRay(x, y).
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i)
      s.rays[stencilIndex(i, j)] = camera.generateRay(x + i * h, y + j * h);
  return s;
}

}  // namespace mfrt::core
