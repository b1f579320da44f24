// See image_writer.h: metadata values that need no image library, so they live in mfrt_core
// itself, not in the lazily opened image I/O module (core/image_io_impl.h).
#include "core/image_writer.h"

namespace mfrt::core {

MetadataMatrix metadataMatrix(const DMat4& m) {
  MetadataMatrix out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out.rowMajor[std::size_t(4 * i + j)] = float(m[j][i]);  // glm: m[column][row]
  return out;
}

}  // namespace mfrt::core
