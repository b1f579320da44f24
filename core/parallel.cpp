// TBB-backed implementation of parallel.h.
#include "core/parallel.h"

#include <tbb/blocked_range2d.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__SSE__) || defined(__x86_64__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define MFRT_HAVE_SSE_CSR 1
#endif

namespace mfrt::core {

void setFlushDenormalsToZero(bool enable) {
#ifdef MFRT_HAVE_SSE_CSR
  _MM_SET_FLUSH_ZERO_MODE(enable ? _MM_FLUSH_ZERO_ON : _MM_FLUSH_ZERO_OFF);
  _MM_SET_DENORMALS_ZERO_MODE(enable ? _MM_DENORMALS_ZERO_ON : _MM_DENORMALS_ZERO_OFF);
#else
  (void)enable;
#endif
}

bool flushDenormalsToZero() {
#ifdef MFRT_HAVE_SSE_CSR
  return _MM_GET_FLUSH_ZERO_MODE() == _MM_FLUSH_ZERO_ON;
#else
  return false;
#endif
}

namespace {
/// Restores the calling thread's flush-to-zero and denormals-are-zero modes on scope exit:
/// the tiles' tasks set both (setFlushDenormalsToZero) and the calling thread runs tasks too,
/// so without this a render would leave a host program's (or Python's) thread flushing
/// denormals afterwards.
class DenormalModeRestore {
 public:
#ifdef MFRT_HAVE_SSE_CSR
  DenormalModeRestore() : m_saved(_mm_getcsr() & kModeBits) {}
  ~DenormalModeRestore() { _mm_setcsr((_mm_getcsr() & ~kModeBits) | m_saved); }

 private:
  static constexpr unsigned kModeBits = _MM_FLUSH_ZERO_MASK | _MM_DENORMALS_ZERO_MASK;
  unsigned m_saved;
#endif
};
}  // namespace

int defaultThreadCount() { return tbb::info::default_concurrency(); }

void parallelForTiles(int width, int height, int tileSize, int threads,
                      const std::function<void(const TileRect&)>& body,
                      const std::function<void()>& onTileDone) {
  const int tilesX = (width + tileSize - 1) / tileSize;
  const int tilesY = (height + tileSize - 1) / tileSize;
  const DenormalModeRestore restoreCallersMode;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
        [&](const tbb::blocked_range2d<int>& r) {
          // The arena's threads are TBB's, so set the FP mode per task, cheaply.
          setFlushDenormalsToZero(true);
          for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty)
            for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
              const TileRect tile{tx * tileSize, ty * tileSize,
                                  std::min(width, (tx + 1) * tileSize),
                                  std::min(height, (ty + 1) * tileSize)};
              body(tile);
              if (onTileDone) onTileDone();
            }
        },
        tbb::simple_partitioner());
  });
}

}  // namespace mfrt::core
