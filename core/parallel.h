// Parallel helpers: TBB stays behind this interface (ARCHITECTURE.md). Every worker
// thread gets flush-to-zero / denormals-are-zero set before it runs a task, so timing
// and results do not depend on which thread took a tile.
#pragma once

#include <functional>

namespace mfrt::core {

/// A rectangle of pixels [x0, x1) x [y0, y1).
struct TileRect {
  int x0, y0, x1, y1;
};

/// Sets FTZ/DAZ on the calling thread (SSE control register); no-op elsewhere.
void setFlushDenormalsToZero(bool enable);

/// True when FTZ is on for the calling thread (for tests).
bool flushDenormalsToZero();

/// Runs `body` over tiles of `tileSize`^2 pixels covering width x height on `threads`
/// threads (0 = all cores). Each tile is passed to exactly one call; calls run
/// concurrently, so `body` must only write state owned by its tile. `onTileDone` (may be
/// empty) is called after each tile, possibly concurrently.
void parallelForTiles(int width, int height, int tileSize, int threads,
                      const std::function<void(const TileRect&)>& body,
                      const std::function<void()>& onTileDone = {});

/// Number of hardware threads TBB would use by default.
int defaultThreadCount();

}  // namespace mfrt::core
