// `mpirun -np N mfrt render`: the frame spread over MPI ranks (issue 21). This header speaks
// the project's own types only -- MPI's headers stay in mpi_render.cpp, which is compiled only
// when CMake finds MPI (MFRT_HAVE_MPI) -- so mfrt.cpp and everything else build without MPI.
// Image-parallel mode: every rank holds the whole scene and renders an interleaved share of
// row stripes; rank 0 gathers the pixels as they were computed (floats copied, never
// re-composited), so the image is bit-identical to one process. Data-parallel mode: bricks
// of a k-d tree, one per rank, (C, T) segments composited on rank 0. docs/distributed.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/kd_decomposition.h"
#include "scenes/mfrt.h"
#include "tools/study.h"

namespace mfrt::tools::mpi {

/// Initialises MPI when this process was started by an MPI launcher (mpirun sets
/// OMPI_COMM_WORLD_SIZE or PMIX_RANK); otherwise does nothing and active() stays false.
void initIfLaunched(int* argc, char*** argv);
/// MPI was initialised (the process runs as a rank, possibly the only one).
bool active();
int rank();  ///< 0 when not active
int size();  ///< 1 when not active
/// Finalises MPI (a no-op when not active). Call once, at a normal exit of every rank.
void finalize();
/// Prints "mfrt: error: rank R of N: what" to stderr and ends the whole job (MPI_Abort
/// with `code`): a failing rank never leaves the others waiting in a collective.
[[noreturn]] void abortJob(const std::string& what, int code);

/// One rank's share of a distributed frame, as rank 0 reports it.
struct RankFigures {
  int rank = 0;
  core::RenderStats stats;       ///< the rank's counters (per-frame counters as the rank's frame has them)
  double renderSeconds = 0.0;    ///< the rank's tiles
  double peakMemoryMiB = 0.0;    ///< the rank's peak resident memory at the end of its share
  std::uint64_t pixels = 0;      ///< pixels the rank rendered (data-parallel: every pixel, its brick's part)
  std::uint64_t activeVoxels = 0;  ///< data-parallel: active voxels of the rank's brick
  /// data-parallel: active voxels the rank loaded (its brick and ghost layer, summed over fields)
  std::uint64_t loadedActiveVoxels = 0;
};

/// A frame rendered over the ranks. On rank 0: the whole film, the counters summed over the
/// ranks (per-frame counters taken once: every rank built the same frame), the per-rank figures
/// and the gather time; on other ranks `result.film` is 1x1 and must not be written.
struct DistributedResult {
  RenderResult result;
  std::vector<RankFigures> ranks;
  /// rank 0: receiving and placing the other ranks' pixels (data-parallel: after a barrier,
  /// receiving the segments, compositing them and filtering the pixels)
  double gatherSeconds = 0.0;
};

/// Image-parallel frame: stripes of options.tileSize rows, stripe s on rank s mod N, each
/// rendered with Renderer::renderTile (bit-identical to the same pixels of render()); the
/// pixels and counters gathered to rank 0. Collective: every rank calls it.
DistributedResult renderImageParallel(const SceneRenderer& renderer, const RenderOptions& options);

/// The bricks of a data-parallel frame, decided before the scene is loaded: the k-d tree over
/// the occupied blocks the scene's volume sources have in their files' topology
/// (volume/volume_layout.h, sourceLayout; no voxel values read). Every rank computes the same.
struct DataPlan {
  core::KdDecomposition kd;
  DMat4 indexToWorld{1.0};        ///< the volume's, column vectors
  std::uint64_t totalWeight = 0;  ///< active voxels of the whole volume, summed over fields
  int ghost = 0;                  ///< ghost voxels loaded beyond each brick face
};

/// Data-parallel frame (docs/distributed.md): the bricks of `plan` (planDataParallel, before
/// the scene was loaded), one per rank (core/kd_decomposition.h, balanced by active voxels); every rank
/// traces every pixel's rays through its brick alone (RayTracer::traceBrick: the same sample
/// positions as one process) and sends one (C, T) segment per ray to rank 0 (direct send),
/// which composites them in the tree's visibility order for the camera, adds the first surface
/// (geometry is replicated) and filters the pixels. With early termination the bricks are
/// marched in that order in turn instead, each rank continuing every ray from the composite in
/// front (pipelined by row bands), so rays stop where one process stops them. Throws
/// UnsupportedError, naming the feature, for what cannot be distributed yet. Collective.
DistributedResult renderDataParallel(const SceneRenderer& renderer, const RenderOptions& options,
                                     const DataPlan& plan);

/// Plans the data-parallel frame of scene file `path` (with `settings`) and makes this rank's
/// VolumeBuilders read only its brick and the ghost voxels (volume/volume_partition.h), their
/// whole-volume figures combined over the ranks by MPI all-reduces (so loading the scene is
/// collective). Call before loadScene, on every rank.
DataPlan planDataParallel(const std::string& path, const std::vector<std::string>& settings);

/// Throws unless the ghost layer loaded for `plan` covers what `scene`'s step needs (a
/// guard: the plan read the step from the same JSON).
void checkGhostLayer(const Scene& scene, const DataPlan& plan);

/// `mpirun -np N mfrt study` (tools/study.h): the collective hooks over MPI_COMM_WORLD. The
/// reference is rendered image-parallel (renderImageParallel: the same bits as one process)
/// and broadcast; the runs' results travel as text to rank 0.
StudyProcesses studyProcesses();

/// Peak resident memory of this process so far, MiB.
double peakMemoryMiB();

}  // namespace mfrt::tools::mpi
