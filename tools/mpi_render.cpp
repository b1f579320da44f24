// See mpi_render.h. The only translation unit with MPI headers. Image-parallel pixels travel
// as the floats the film holds (C, A, T and the AOVs), so placing them on rank 0 changes no
// bit; data-parallel segments travel as doubles (C, T, ln T and two counters per ray);
// counters travel as the uint64 table of core/render_stats.h. Only the main thread calls MPI.
#include "tools/mpi_render.h"

#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

#include "accel/surface_scene.h"
#include "core/errors.h"
#include "core/front_to_back.h"
#include "core/kd_decomposition.h"
#include "core/optical_sample.h"
#include "core/parallel.h"
#include "scenes/brick_clip.h"
#include "scenes/frame_setup.h"
#include "scenes/light_visibility.h"
#include "scenes/ray_tracer.h"
#include "scenes/renderer.h"
#include "scenes/surface_shading.h"
#include "scenes/scene_patch.h"
#include "volume/volume.h"
#include "volume/volume_integrator.h"
#include "volume/volume_layout.h"
#include "volume/volume_partition.h"

namespace mfrt::tools::mpi {
namespace {

bool g_active = false;
int g_rank = 0;
int g_size = 1;

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Floats per pixel on the wire: r g b a T samples subdivisions.
constexpr int kPixelFloats = 7;

/// Counters that describe the frame, not the work (core/render_stats.h: set once per frame):
/// every rank builds the same frame, so the sum takes them once.
bool perFrameCounter(const char* name) {
  return !std::strcmp(name, "regionBoxes") || !std::strcmp(name, "visibleBlocks") ||
         !std::strcmp(name, "skippedBlocks") || !std::strcmp(name, "nonFiniteVoxelValues");
}

/// Rows [y0, y1) of stripe `s` of `height` rows of `stripe` rows each.
void stripeRows(int s, int stripe, int height, int& y0, int& y1) {
  y0 = s * stripe;
  y1 = std::min(height, y0 + stripe);
}

}  // namespace

void initIfLaunched(int* argc, char*** argv) {
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK") && !std::getenv("PMI_RANK"))
    return;
  int provided = 0;
  // The renderer's threads (TBB) never call MPI: only the main thread does.
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  // Errors end the job rather than returning codes nobody would check.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_ARE_FATAL);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_active = true;
}

bool active() { return g_active; }
int rank() { return g_rank; }
int size() { return g_size; }

void finalize() {
  if (!g_active) return;
  MPI_Finalize();
  g_active = false;
}

void abortJob(const std::string& what, int code) {
  std::fprintf(stderr, "mfrt: error: rank %d of %d: %s\n", g_rank, g_size, what.c_str());
  std::fflush(stderr);
  if (g_active) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

double peakMemoryMiB() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

DistributedResult renderImageParallel(const SceneRenderer& sceneRenderer, const RenderOptions& options) {
  const scenes::Renderer& renderer = sceneRenderer.renderer();
  const Scene& scene = sceneRenderer.scene();
  const int width = scene.camera.width(), height = scene.camera.height();
  const int stripe = options.tileSize > 0 ? options.tileSize : 16;
  const int stripes = (height + stripe - 1) / stripe;
  const int n = size(), me = rank();
  // The gathered floats are counted in int (MPI_Gatherv).
  if (std::size_t(width) * height * kPixelFloats > std::size_t(std::numeric_limits<int>::max()))
    throw UnsupportedError("image-parallel: a " + std::to_string(width) + "x" + std::to_string(height) +
                           " image exceeds what one gather carries (2^31 floats)");

  // This rank's stripes, rendered in order and packed row after row.
  RenderOptions mine = options;
  mine.progress = {};
  std::vector<float> packed;
  core::RenderStats stats;
  bool haveFrameCounters = false;
  std::string kernel;
  const auto start = Clock::now();
  for (int s = me; s < stripes; s += n) {
    int y0, y1;
    stripeRows(s, stripe, height, y0, y1);
    const RenderResult part = renderer.renderTile({0, y0, width, y1}, mine);
    for (const auto& c : core::RenderStats::counters()) {
      if (!perFrameCounter(c.name)) stats.*c.member += part.stats.*c.member;
      else if (!haveFrameCounters) stats.*c.member = part.stats.*c.member;
    }
    haveFrameCounters = true;
    kernel = part.kernel;
    const core::Film& f = part.film;
    for (int y = 0; y < f.height(); ++y)
      for (int x = 0; x < width; ++x) {
        const Vec4& c = f.rgba(x, y);
        packed.insert(packed.end(), {c.r, c.g, c.b, c.a, f.transparency(x, y), f.samples(x, y),
                                     f.subdivisions(x, y)});
      }
  }
  const double renderSeconds = secondsSince(start);

  DistributedResult out{RenderResult{core::Film(me == 0 ? width : 1, me == 0 ? height : 1, scene.output.aovs),
                                     {}, renderer.buildSeconds(), 0.0, false, kernel},
                        {}, 0.0};

  // Per-rank figures: counters, then render seconds and peak memory as doubles.
  constexpr int kCounters = int(core::RenderStats::kCounterCount);
  std::vector<std::uint64_t> myCounters;
  for (const auto& c : core::RenderStats::counters()) myCounters.push_back(stats.*c.member);
  myCounters.push_back(std::uint64_t(packed.size() / kPixelFloats));
  const double myTimes[2] = {renderSeconds, peakMemoryMiB()};
  std::vector<std::uint64_t> allCounters(me == 0 ? std::size_t(n) * (kCounters + 1) : 0);
  std::vector<double> allTimes(me == 0 ? std::size_t(n) * 2 : 0);
  MPI_Gather(myCounters.data(), kCounters + 1, MPI_UINT64_T, allCounters.data(), kCounters + 1,
             MPI_UINT64_T, 0, MPI_COMM_WORLD);
  MPI_Gather(myTimes, 2, MPI_DOUBLE, allTimes.data(), 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);

  // Pixels: one Gatherv of every rank's packed stripes.
  const auto gatherStart = Clock::now();
  const int myCount = int(packed.size());
  std::vector<int> counts(me == 0 ? n : 0), displs(me == 0 ? n : 0);
  MPI_Gather(&myCount, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<float> all;
  if (me == 0) {
    std::size_t total = 0;
    for (int r = 0; r < n; ++r) {
      displs[r] = int(total);
      total += std::size_t(counts[r]);
    }
    all.resize(total);
  }
  MPI_Gatherv(packed.data(), myCount, MPI_FLOAT, all.data(), counts.data(), displs.data(), MPI_FLOAT,
              0, MPI_COMM_WORLD);
  if (me != 0) return out;

  core::Film& film = out.result.film;
  for (int r = 0; r < n; ++r) {
    const float* p = all.data() + displs[r];
    for (int s = r; s < stripes; s += n) {
      int y0, y1;
      stripeRows(s, stripe, height, y0, y1);
      for (int y = y0; y < y1; ++y)
        for (int x = 0; x < width; ++x, p += kPixelFloats) {
          film.setPixel(x, y, Vec3(p[0], p[1], p[2]), p[3], p[4]);
          film.setAovs(x, y, p[5], p[6]);
        }
    }
  }
  out.gatherSeconds = secondsSince(gatherStart);

  for (int r = 0; r < n; ++r) {
    RankFigures fig;
    fig.rank = r;
    const std::uint64_t* c = allCounters.data() + std::size_t(r) * (kCounters + 1);
    int i = 0;
    for (const auto& counter : core::RenderStats::counters()) {
      fig.stats.*counter.member = c[i];
      if (!perFrameCounter(counter.name) || r == 0) out.result.stats.*counter.member += c[i];
      ++i;
    }
    fig.pixels = c[kCounters];
    fig.renderSeconds = allTimes[2 * r];
    fig.peakMemoryMiB = allTimes[2 * r + 1];
    out.result.renderSeconds = std::max(out.result.renderSeconds, fig.renderSeconds);
    out.ranks.push_back(fig);
  }
  return out;
}

namespace {

/// What data-parallel rendering cannot do yet; each would give a different image, so the
/// render is refused with the feature's name and scene key.
void refuseUndistributable(const Scene& scene, const scenes::FrameSetup& frame) {
  const auto refuse = [](const std::string& what) {
    throw UnsupportedError("--distribute data: " + what + "; render with --distribute image (every rank holds the whole scene)");
  };
  if (!scene.volume) refuse("the scene has no volume to split into bricks");
  if (scene.integrator.adaptiveRule == core::AdaptiveRule::ErrorEstimate && scene.integrator.maxSubdivisionDepth > 0)
    refuse("the error-controlled adaptive rule (integrator.adaptive = errorEstimate) weighs a span by the "
           "transparency in front of it, which a brick does not know");
  if (scene.shadows.method == scenes::ShadowSettings::Method::Rays)
    refuse("shadow rays (shadows.method = rays) cross bricks from every shaded sample and are not distributed; "
           "shadows.method = field (the shadow grid) is");
  if (scene.filter.type == scenes::FilterSettings::Type::Tensor)
    refuse("the tensor filter (filter.type = tensor) accumulates a neighbourhood along whole rays");
  if (frame.filter.neighbourAdaptive())
    refuse("the neighbour rule (filter.neighbourThreshold) compares whole rays of neighbouring pixels; use --spp N");
  for (std::size_t i = 0; i < scene.meshes.size(); ++i)
    if (scene.meshes[i].material.opacity < 1.0)
      refuse("semi-transparent surfaces (meshes[" + std::to_string(i) + "].material.opacity < 1) interleave "
             "volume stretches with surface layers");
}

/// Doubles per ray on the wire: C (3), T, ln T, samples, subdivisions.
constexpr int kSegmentDoubles = 7;

/// Counters of the rays and pixels (the filter's): every rank traces the same rays, so the
/// sum over ranks takes them once, from rank 0's compositing pass.
bool perRayCounter(const char* name) {
  return !std::strcmp(name, "rays") || !std::strcmp(name, "adaptivePixels") ||
         !std::strcmp(name, "refinedPixels") || !std::strcmp(name, "tensorPixels") ||
         !std::strcmp(name, "tensorFallbacks") || !std::strcmp(name, "tensorClamps");
}

/// Data-parallel shadows of the first surfaces (shadows.method = field; meshes are replicated,
/// shaded on rank 0): a surface point inside the shadow grid's box looks the grid up as one
/// process does; for a point outside it every rank marches the shadow ray's piece in its brick
/// (scenes::shadowOpticalDepth, cut at the shadow march's grid points at the brick faces), and
/// the depths per ray and light are summed on rank 0 (MPI_Reduce).
struct SurfaceShadows {
  std::size_t lights = 0;     ///< 0: surfaces unshadowed (no shadows, lights or meshes)
  std::vector<double> depths;  ///< per ray, per light: summed optical depth (rank 0), 0 where unused
  bool active() const { return lights > 0; }
  const double* depthsOf(std::size_t ray) const { return active() ? depths.data() + ray * lights : nullptr; }
};

/// One ray's surface visibility on rank 0: the surfaces by Embree shadow rays, then the
/// volume by the shadow grid or, outside its box, the ray's summed depth (as
/// scenes::LightVisibilityTracer in one process).
class ComposedVisibility final : public volume::LightVisibility {
 public:
  ComposedVisibility(const scenes::FrameSetup& frame, const double* depths) : m_frame(frame), m_depths(depths) {}
  double visibility(const DVec3& p, std::size_t light, const DVec3& toLight, double distance) override {
    const double t = scenes::surfaceTransparency(m_frame, p, toLight, distance);
    if (t == 0.0) return 0.0;
    const scenes::ShadowGrid& grid = m_frame.shadowGrids[light];
    if (grid.contains(p)) return t * grid.lookup(p);
    return t * scenes::transparencyOfDepth(m_frame, m_depths[light]);
  }

 private:
  const scenes::FrameSetup& m_frame;
  const double* m_depths;
};

/// Records, per light, this rank's brick piece of the shadow ray from a surface point outside
/// the shadow grid's box (the shading itself is rank 0's).
class BrickShadowRecorder final : public volume::LightVisibility {
 public:
  BrickShadowRecorder(const scenes::FrameSetup& frame, const scenes::BrickClip& brick)
      : m_frame(frame), m_brick(brick), m_volume(frame.makeIntegrator()) {}
  double* depths = nullptr;
  double visibility(const DVec3& p, std::size_t light, const DVec3& toLight, double distance) override {
    if (!m_frame.shadowGrids[light].contains(p))
      depths[light] = scenes::shadowOpticalDepth(m_frame, *m_volume, core::Ray{p, toLight}, 0.0, distance, &m_brick,
                                                 m_intervals, m_scratch);
    return 1.0;
  }

 private:
  const scenes::FrameSetup& m_frame;
  const scenes::BrickClip& m_brick;
  std::unique_ptr<volume::VolumeIntegrator> m_volume;
  std::vector<core::Interval> m_intervals;
  scenes::RaySetupScratch m_scratch;
};

/// Collective: the surface shadows of every ray of the frame (SurfaceShadows), summed on rank 0.
SurfaceShadows surfaceShadows(const Scene& scene, const scenes::FrameSetup& frame, const scenes::BrickClip& brick,
                              int raysPerPixel, const RenderOptions& options) {
  SurfaceShadows out;
  if (!frame.surfaces || scene.lights.empty() || frame.shadowGrids.empty()) return out;
  out.lights = scene.lights.size();
  const core::Camera& camera = scene.camera;
  const int width = camera.width(), height = camera.height();
  const std::size_t count = std::size_t(width) * height * std::size_t(raysPerPixel) * out.lights;
  if (count > std::size_t(std::numeric_limits<int>::max()))
    throw UnsupportedError("--distribute data: " + std::to_string(count) +
                           " surface shadow depths exceed what one message carries (2^31 doubles)");
  out.depths.assign(count, 0.0);
  const int tileSize = options.tileSize > 0 ? options.tileSize : 16;
  core::parallelForTiles(width, height, tileSize, options.threads, [&](const core::TileRect& tile) {
    core::RenderStats scratch;
    BrickShadowRecorder recorder(frame, brick);
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        std::size_t j = (std::size_t(y) * width + x) * std::size_t(raysPerPixel);
        frame.filter.shade(x, y, [&](double ix, double iy, const scenes::TensorFrame&) {
          const core::Ray r = camera.generateRay(ix, iy);
          const accel::SurfaceHit hit = frame.surfaces->intersect(r, 0.0, INFINITY);
          recorder.depths = out.depths.data() + j * out.lights;
          ++j;
          if (hit.hit()) scenes::shadeSurface(scene, hit, r, &recorder);  // the same shadow rays as rank 0's shading
          return scenes::TracedRay{};
        }, scratch);
      }
  });
  MPI_Reduce(rank() == 0 ? MPI_IN_PLACE : out.depths.data(), out.depths.data(), int(count), MPI_DOUBLE, MPI_SUM, 0,
             MPI_COMM_WORLD);
  if (rank() != 0) out.depths = {};
  return out;
}

/// The composited volume of a data-parallel ray in `acc`, the replicated geometry's first
/// surface behind it (shaded as the ray level shades it; none when `surfaceHidden`, the ray
/// terminated in front), as the TracedRay the filter takes.
scenes::TracedRay finishRay(const Scene& scene, const scenes::FrameSetup& frame, double ix, double iy,
                            bool surfaceHidden, core::FrontToBack& acc, scenes::TracedRay t,
                            const SurfaceShadows& shadows, std::size_t ray) {
  if (frame.surfaces && !surfaceHidden) {
    const core::Ray r = scene.camera.generateRay(ix, iy);
    const accel::SurfaceHit hit = frame.surfaces->intersect(r, 0.0, INFINITY);
    if (hit.hit()) {
      core::OpticalSample surface;
      ComposedVisibility vis(frame, shadows.depthsOf(ray));
      surface.color = scenes::shadeSurface(scene, hit, r, shadows.active() ? &vis : nullptr);
      surface.extinction = INFINITY;
      acc.composite(surface, 1.0);
      t.surface = true;
    }
  }
  t.color = acc.color();
  t.transparency = acc.transparency();
  t.logTransparency = acc.logTransparency();
  return t;
}

/// Every rank's figures on rank 0 (empty elsewhere): its counters, then its brick's weight
/// and loaded active voxels (kCounterCount + 2 per rank); its render time and peak memory.
struct RankGather {
  std::vector<std::uint64_t> counters;
  std::vector<double> times;
};

/// Collective: gathers this rank's figures on rank 0.
RankGather gatherRankFigures(const core::RenderStats& stats, std::uint64_t brickWeight, std::uint64_t loadedVoxels,
                             double renderSeconds, int me, int ranks) {
  constexpr int kCounters = int(core::RenderStats::kCounterCount);
  std::vector<std::uint64_t> mine;
  for (const auto& c : core::RenderStats::counters()) mine.push_back(stats.*c.member);
  mine.push_back(brickWeight);
  mine.push_back(loadedVoxels);
  const double myTimes[2] = {renderSeconds, peakMemoryMiB()};
  RankGather all;
  all.counters.resize(me == 0 ? std::size_t(ranks) * (kCounters + 2) : 0);
  all.times.resize(me == 0 ? std::size_t(ranks) * 2 : 0);
  MPI_Gather(mine.data(), kCounters + 2, MPI_UINT64_T, all.counters.data(), kCounters + 2, MPI_UINT64_T, 0,
             MPI_COMM_WORLD);
  MPI_Gather(myTimes, 2, MPI_DOUBLE, all.times.data(), 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  return all;
}

/// Rank 0's statistics of a data-parallel frame: the per-ray counters from its compositing
/// pass, the others summed over the ranks (per-frame ones from rank 0), and each rank's
/// figures from the gathered ones.
void addRankFigures(DistributedResult& out, const core::RenderStats& composeStats, const RankGather& gathered,
                    int ranks, std::uint64_t pixels) {
  constexpr std::size_t kCounters = core::RenderStats::kCounterCount;
  const std::vector<std::uint64_t>& allCounters = gathered.counters;
  const std::vector<double>& allTimes = gathered.times;
  for (const auto& c : core::RenderStats::counters())
    if (perRayCounter(c.name)) out.result.stats.*c.member = composeStats.*c.member;
  for (int r = 0; r < ranks; ++r) {
    RankFigures fig;
    fig.rank = r;
    const std::uint64_t* c = allCounters.data() + std::size_t(r) * (kCounters + 2);
    int i = 0;
    for (const auto& counter : core::RenderStats::counters()) {
      fig.stats.*counter.member = c[i];
      if (!perRayCounter(counter.name) && (!perFrameCounter(counter.name) || r == 0))
        out.result.stats.*counter.member += c[i];
      ++i;
    }
    fig.activeVoxels = c[kCounters];
    fig.loadedActiveVoxels = c[kCounters + 1];
    fig.pixels = pixels;
    fig.renderSeconds = allTimes[2 * r];
    fig.peakMemoryMiB = allTimes[2 * r + 1];
    out.result.renderSeconds = std::max(out.result.renderSeconds, fig.renderSeconds);
    out.ranks.push_back(fig);
  }
}

}  // namespace

namespace {

/// Ghost voxels per side for a world step `worldStep` on the volume whose index-to-world
/// transform is `indexToWorld` (docs/distributed.md): reach + ceil(s), s the largest index-space
/// displacement along an axis of one step in any direction (the row norms of world-to-index);
/// reach 2 for primary rays (central differences), 1 for the shadow grid's rays (trilinear only).
int ghostVoxels(double worldStep, const DMat4& indexToWorld, int reach = 2) {
  const glm::dmat3 w = glm::inverse(glm::dmat3(indexToWorld));
  double rowNorm = 0.0;
  for (int a = 0; a < 3; ++a) rowNorm = std::max(rowNorm, std::abs(w[0][a]) + std::abs(w[1][a]) + std::abs(w[2][a]));
  const double s = worldStep * rowNorm;
  if (!std::isfinite(s) || s > 1e6) throw UnsupportedError("--distribute data: a step of " + std::to_string(s) + " voxels");
  return reach + int(std::ceil(s));
}

/// Mean voxel edge of `indexToWorld` (as volume::Volume::voxelSize: the cube root of the voxel volume).
double meanVoxel(const DMat4& indexToWorld) { return std::cbrt(std::abs(glm::determinant(glm::dmat3(indexToWorld)))); }

/// The MPI all-reduce of one field's brick totals over the ranks (volume_partition.h).
void reduceTotals(volume::FieldTotals& t) {
  std::uint64_t counts[2] = {t.activeVoxels, t.nonFiniteValues};
  MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  double lo = t.minValue, hi = -t.maxValue;  // one MIN for both
  double range[2] = {lo, hi};
  MPI_Allreduce(MPI_IN_PLACE, range, 2, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  int box[6] = {t.activeLower.x, t.activeLower.y, t.activeLower.z, -t.activeUpper.x, -t.activeUpper.y, -t.activeUpper.z};
  // An empty box is (INT_MAX, INT_MIN): negating INT_MIN overflows, so clamp it first.
  for (int a = 0; a < 3; ++a)
    if (t.activeUpper[a] < -std::numeric_limits<int>::max()) box[3 + a] = std::numeric_limits<int>::max();
  MPI_Allreduce(MPI_IN_PLACE, box, 6, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  t.activeVoxels = counts[0];
  t.nonFiniteValues = counts[1];
  t.minValue = range[0];
  t.maxValue = -range[1];
  t.activeLower = IVec3(box[0], box[1], box[2]);
  t.activeUpper = IVec3(-box[3], -box[4], -box[5]);
}

/// In-place all-reduce sum of `count` values, in chunks a message's int count carries.
template <class T>
void allReduceSum(T* values, std::size_t count, MPI_Datatype type) {
  constexpr std::size_t kChunk = std::size_t(1) << 28;
  for (std::size_t at = 0; at < count; at += kChunk)
    MPI_Allreduce(MPI_IN_PLACE, values + at, int(std::min(kChunk, count - at)), type, MPI_SUM, MPI_COMM_WORLD);
}

}  // namespace

DataPlan planDataParallel(const std::string& path, const std::vector<std::string>& settings) {
  const scenes::VolumeSourcesOfScene sources = scenes::readVolumeSources(path, settings);
  const volume::OccupiedLayout layout = volume::sourceLayout(sources.fields);
  DataPlan plan{core::KdDecomposition::build(layout.blocks, volume::OccupiedLayout::kBlockSize, size()),
                layout.indexToWorld, 0, 0};
  for (const core::WeightedBlock& b : layout.blocks) plan.totalWeight += b.weight;
  plan.ghost = ghostVoxels(sources.stepVoxels * meanVoxel(layout.indexToWorld), layout.indexToWorld);
  // The shadow grid's rays march at the shadow step: their span crossing a face reaches up to
  // one shadow step past it.
  if (sources.shadowStepVoxels > 0.0)
    plan.ghost = std::max(plan.ghost, ghostVoxels(sources.shadowStepVoxels * meanVoxel(layout.indexToWorld),
                                                  layout.indexToWorld, 1));
  // A decoder shadow field's stored voxels are the source fields' active ones dilated by one
  // (volume/shadow_field.h): one more ghost voxel, so that the dilation is exact across the
  // whole ghost layer the march reads.
  if (sources.shadowFields) ++plan.ghost;
  auto part = std::make_shared<volume::VolumePartition>();
  const core::KdBrick& mine = plan.kd.bricks()[std::size_t(rank())];
  part->lower = mine.lower;
  part->upper = mine.upper;
  part->ghost = plan.ghost;
  part->reduce = reduceTotals;
  part->indexToWorld = layout.indexToWorld;
  part->sumDoubles = [](double* values, std::size_t count) { allReduceSum(values, count, MPI_DOUBLE); };
  part->sumFloats = [](float* values, std::size_t count) { allReduceSum(values, count, MPI_FLOAT); };
  part->unionBox = [](IVec3& lower, IVec3& upper) {
    // An empty box is (INT_MAX, INT_MIN)-like: clamp before negating, then one MIN for both ends.
    int box[6];
    for (int a = 0; a < 3; ++a) {
      box[a] = lower[a];
      box[3 + a] = upper[a] < -std::numeric_limits<int>::max() ? std::numeric_limits<int>::max() : -upper[a];
    }
    MPI_Allreduce(MPI_IN_PLACE, box, 6, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    lower = IVec3(box[0], box[1], box[2]);
    upper = IVec3(-box[3], -box[4], -box[5]);
  };
  volume::setVolumePartition(part);
  return plan;
}

void checkGhostLayer(const Scene& scene, const DataPlan& plan) {
  if (!scene.volume) return;
  int need = ghostVoxels(scene.worldStep(), plan.indexToWorld);
  if (scene.shadows.method == scenes::ShadowSettings::Method::Field)
    need = std::max(need, ghostVoxels(scene.shadows.stepVoxels * scene.volume->fields->voxelSize(), plan.indexToWorld, 1));
  if (need > plan.ghost)
    throw Error("--distribute data: the scene's step needs " + std::to_string(need) + " ghost voxels, " +
                std::to_string(plan.ghost) + " were loaded (planned from the scene file's integrator.step and shadows.step)");
}

namespace {

/// Doubles per ray in the ordered pipeline: C (3), T, ln T, samples, subdivisions, terminated.
constexpr int kStateDoubles = 8;

/// Data-parallel frame with early termination: the bricks marched front to back in turn
/// (see renderDataParallel), the last one's composites sent to rank 0, which adds the first
/// surface where the ray did not terminate (as RayTracer::trace does) and filters the pixels.
DistributedResult renderOrdered(const SceneRenderer& sceneRenderer, const RenderOptions& options,
                                const DataPlan& plan, const std::vector<int>& order,
                                const scenes::BrickClip& clip, int raysPerPixel) {
  const scenes::Renderer& renderer = sceneRenderer.renderer();
  const scenes::FrameSetup& frame = renderer.frame();
  const Scene& scene = sceneRenderer.scene();
  const core::Camera& camera = scene.camera;
  const int width = camera.width(), height = camera.height();
  const int n = size(), me = rank();
  const std::size_t rays = std::size_t(width) * height * std::size_t(raysPerPixel);
  if (rays * kStateDoubles > std::size_t(std::numeric_limits<int>::max()))
    throw UnsupportedError("--distribute data: " + std::to_string(rays) +
                           " rays per frame exceed what one message carries (2^31 doubles)");
  const int position = int(std::find(order.begin(), order.end(), me) - order.begin());
  const int prev = position > 0 ? order[std::size_t(position) - 1] : -1;
  const int next = position + 1 < n ? order[std::size_t(position) + 1] : -1;
  const int tileSize = options.tileSize > 0 ? options.tileSize : 16;
  const std::size_t perRow = std::size_t(width) * std::size_t(raysPerPixel) * kStateDoubles;

  std::vector<double> state(rays * kStateDoubles, 0.0);
  if (prev < 0)
    for (std::size_t j = 0; j < rays; ++j) state[j * kStateDoubles + 3] = 1.0;  // T = 1: fresh rays
  core::RenderStats stats;
  std::mutex statsMutex;
  const auto start = Clock::now();
  // Bands of rows: about four per rank, so the pipeline fills quickly.
  const int band = std::max(1, (height + 4 * n - 1) / (4 * n));
  for (int y0 = 0; y0 < height; y0 += band) {
    const int y1 = std::min(height, y0 + band);
    double* chunk = state.data() + std::size_t(y0) * perRow;
    const int count = int(std::size_t(y1 - y0) * perRow);
    if (prev >= 0) MPI_Recv(chunk, count, MPI_DOUBLE, prev, y0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    core::parallelForTiles(width, y1 - y0, tileSize, options.threads, [&](const core::TileRect& local) {
      core::RenderStats tileStats;
      scenes::RayTracer tracer(frame, 0.0);
      for (int y = local.y0 + y0; y < local.y1 + y0; ++y)
        for (int x = local.x0; x < local.x1; ++x) {
          double* s = state.data() + (std::size_t(y) * width + x) * raysPerPixel * kStateDoubles;
          frame.filter.shade(x, y, [&](double px, double py, const scenes::TensorFrame&) {
            double* r = s;
            s += kStateDoubles;
            if (r[7] != 0.0) return scenes::TracedRay{};  // terminated in a brick in front
            const scenes::BrickEntry entry{DVec3(r[0], r[1], r[2]), r[3], r[4], std::uint64_t(r[5])};
            const scenes::TracedRay t = tracer.traceBrick(camera.generateRay(px, py), clip, tileStats, entry);
            r[0] = t.color.x, r[1] = t.color.y, r[2] = t.color.z;
            r[3] = t.transparency, r[4] = t.logTransparency;
            r[5] += double(t.counters.samples), r[6] += double(t.counters.subdivisions);
            r[7] = t.counters.terminatedEarly ? 1.0 : 0.0;
            return t;
          }, tileStats);
        }
      tracer.addTracerCounts(tileStats);
      std::lock_guard<std::mutex> lock(statsMutex);
      stats += tileStats;
    });
    if (next >= 0) MPI_Send(chunk, count, MPI_DOUBLE, next, y0, MPI_COMM_WORLD);
  }
  const SurfaceShadows shadows = surfaceShadows(scene, frame, clip, raysPerPixel, options);
  const double renderSeconds = secondsSince(start);
  // The last brick in the order holds every ray's composite.
  const auto composeStart = Clock::now();
  const int last = order.back();
  if (me == last && me != 0) MPI_Send(state.data(), int(state.size()), MPI_DOUBLE, 0, height, MPI_COMM_WORLD);
  if (me == 0 && last != 0)
    MPI_Recv(state.data(), int(state.size()), MPI_DOUBLE, last, height, MPI_COMM_WORLD, MPI_STATUS_IGNORE);

  // Per-rank figures.
  const RankGather figures = gatherRankFigures(stats, plan.kd.bricks()[std::size_t(me)].weight, volume::loadedActiveVoxels(*scene.volume->fields),
                                               renderSeconds, me, n);

  DistributedResult out{RenderResult{core::Film(me == 0 ? width : 1, me == 0 ? height : 1, scene.output.aovs),
                                     {}, renderer.buildSeconds(), 0.0, false, {}},
                        {}, 0.0};
  if (me != 0) return out;

  core::RenderStats composeStats;
  core::Film& film = out.result.film;
  core::parallelForTiles(width, height, tileSize, options.threads, [&](const core::TileRect& tile) {
    core::RenderStats tileStats;
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        const double* s = state.data() + (std::size_t(y) * width + x) * raysPerPixel * kStateDoubles;
        const scenes::FilteredPixel px = frame.filter.shade(x, y, [&](double ix, double iy, const scenes::TensorFrame&) {
          const double* r = s;
          s += kStateDoubles;
          core::FrontToBack acc = core::FrontToBack::resumed(DVec3(r[0], r[1], r[2]), r[3], r[4]);
          scenes::TracedRay t;
          t.counters.samples = std::uint64_t(r[5]);
          t.counters.subdivisions = std::uint64_t(r[6]);
          t.counters.terminatedEarly = r[7] != 0.0;
          // The first surface, unless the ray terminated in front of it (RayTracer::trace).
          return finishRay(scene, frame, ix, iy, t.counters.terminatedEarly, acc, t, shadows,
                           std::size_t(r - state.data()) / kStateDoubles);
        }, tileStats);
        film.setPixel(x, y, Vec3(px.color), float(-std::expm1(px.logTransparency)), float(px.transparency));
        film.setAovs(x, y, float(px.samples), float(px.subdivisions));
      }
    std::lock_guard<std::mutex> lock(statsMutex);
    composeStats += tileStats;
  });
  out.gatherSeconds = secondsSince(composeStart);

  addRankFigures(out, composeStats, figures, n, std::uint64_t(width) * height);
  out.result.kernel = scenes::RayTracer(frame, 0.0).kernelName();
  return out;
}

}  // namespace

DistributedResult renderDataParallel(const SceneRenderer& sceneRenderer, const RenderOptions& options,
                                     const DataPlan& plan) {
  const scenes::Renderer& renderer = sceneRenderer.renderer();
  const scenes::FrameSetup& frame = renderer.frame();
  const Scene& scene = sceneRenderer.scene();
  refuseUndistributable(scene, frame);
  const core::Camera& camera = scene.camera;
  const int width = camera.width(), height = camera.height();
  const int n = size(), me = rank();

  // The bricks: planned before the load, the same tree on every rank.
  const core::KdDecomposition& kd = plan.kd;
  if (kd.bricks().size() != std::size_t(n)) throw Error("--distribute data: the plan has a different number of bricks");
  const DMat4 worldToIndex = glm::inverse(plan.indexToWorld);
  const core::KdBrick& mine = kd.bricks()[std::size_t(me)];
  // This rank's brick as its volume partition holds it (planDataParallel), the planes the shadow grid cut at.
  const scenes::BrickClip clip = scenes::brickClipOf(*volume::volumePartition());

  // Rays per pixel: fixed for the plans accepted here (one, or N x N explicit rays).
  int raysPerPixel = 0;
  {
    core::RenderStats scratch;
    frame.filter.shade(0, 0, [&](double, double, const scenes::TensorFrame&) {
      ++raysPerPixel;
      return scenes::TracedRay{};
    }, scratch);
  }
  const std::size_t rays = std::size_t(width) * height * std::size_t(raysPerPixel);
  // One MPI message per rank, counted in int.
  if (rays * kSegmentDoubles > std::size_t(std::numeric_limits<int>::max()))
    throw UnsupportedError("--distribute data: " + std::to_string(rays) +
                           " rays per frame exceed what one message per rank carries (2^31 doubles)");

  // The bricks front to back for the camera (the same order for every ray).
  const core::Camera::Desc& cam = camera.desc();
  const std::vector<int> order =
      cam.projection == core::Projection::Perspective
          ? kd.orderFromPoint(DVec3(worldToIndex * DVec4(cam.position, 1.0)))
          : kd.orderAlong(DVec3(worldToIndex * DVec4(glm::normalize(cam.lookAt - cam.position), 0.0)));
  core::RenderStats stats;
  std::mutex statsMutex;
  const int tileSize = options.tileSize > 0 ? options.tileSize : 16;

  // Early termination (integrator.terminationTransparency > 0): whether a ray may stop in a
  // brick depends on the bricks in front, so the bricks are marched front to back in turn, each
  // continuing every ray from the composite of those in front (RayTracer::traceBrick with a
  // BrickEntry): the same operations in the same order as one process, termination included.
  // Pipelined by row bands: a rank marches band b + 1 while the next in order marches band b.
  if (scene.integrator.terminationTransparency > 0.0)
    return renderOrdered(sceneRenderer, options, plan, order, clip, raysPerPixel);

  // Otherwise every rank marches its brick at once, and rank 0 composites the segments.
  // This rank's segment of every ray, in the filter's order per pixel.
  std::vector<double> segments(rays * kSegmentDoubles);
  const auto start = Clock::now();
  core::parallelForTiles(width, height, tileSize, options.threads, [&](const core::TileRect& tile) {
    core::RenderStats tileStats;
    scenes::RayTracer tracer(frame, 0.0);
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        double* out = segments.data() + (std::size_t(y) * width + x) * raysPerPixel * kSegmentDoubles;
        frame.filter.shade(x, y, [&](double px, double py, const scenes::TensorFrame&) {
          const scenes::TracedRay t = tracer.traceBrick(camera.generateRay(px, py), clip, tileStats);
          out[0] = t.color.x, out[1] = t.color.y, out[2] = t.color.z;
          out[3] = t.transparency, out[4] = t.logTransparency;
          out[5] = double(t.counters.samples), out[6] = double(t.counters.subdivisions);
          out += kSegmentDoubles;
          return t;
        }, tileStats);
      }
    tracer.addTracerCounts(tileStats);
    std::lock_guard<std::mutex> lock(statsMutex);
    stats += tileStats;
  });
  const SurfaceShadows shadows = surfaceShadows(scene, frame, clip, raysPerPixel, options);
  const double renderSeconds = secondsSince(start);

  // Direct send: every rank's segments to rank 0 (one message each). The barrier first, so
  // that gatherSeconds is the transfer and compositing, not waiting for the slowest rank.
  MPI_Barrier(MPI_COMM_WORLD);
  const auto composeStart = Clock::now();
  std::vector<double> all(me == 0 ? segments.size() * std::size_t(n) : 0);
  MPI_Gather(segments.data(), int(segments.size()), MPI_DOUBLE, all.data(), int(segments.size()),
             MPI_DOUBLE, 0, MPI_COMM_WORLD);
  segments = {};

  // Per-rank figures.
  const RankGather figures = gatherRankFigures(stats, mine.weight, volume::loadedActiveVoxels(*scene.volume->fields),
                                               renderSeconds, me, n);

  DistributedResult out{RenderResult{core::Film(me == 0 ? width : 1, me == 0 ? height : 1, scene.output.aovs),
                                     {}, renderer.buildSeconds(), 0.0, false, {}},
                        {}, 0.0};
  if (me != 0) return out;

  // Rank 0: front to back in the tree's visibility order (the same for every ray of the
  // camera), then the first surface, then the pixel filter.
  core::RenderStats composeStats;
  core::Film& film = out.result.film;
  core::parallelForTiles(width, height, tileSize, options.threads, [&](const core::TileRect& tile) {
    core::RenderStats tileStats;
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        const std::size_t first = (std::size_t(y) * width + x) * raysPerPixel;
        std::size_t j = first;
        const scenes::FilteredPixel px = frame.filter.shade(x, y, [&](double ix, double iy, const scenes::TensorFrame&) {
          core::FrontToBack acc;
          scenes::TracedRay t;
          for (int b : order) {
            const double* s = all.data() + (std::size_t(b) * rays + j) * kSegmentDoubles;
            acc.compositeSegment(DVec3(s[0], s[1], s[2]), s[3]);  // (C1 + T1 C2, T1 T2)
            t.counters.samples += std::uint64_t(s[5]);
            t.counters.subdivisions += std::uint64_t(s[6]);
          }
          return finishRay(scene, frame, ix, iy, false, acc, t, shadows, j++);
        }, tileStats);
        film.setPixel(x, y, Vec3(px.color), float(-std::expm1(px.logTransparency)), float(px.transparency));
        film.setAovs(x, y, float(px.samples), float(px.subdivisions));
      }
    std::lock_guard<std::mutex> lock(statsMutex);
    composeStats += tileStats;
  });
  out.gatherSeconds = secondsSince(composeStart);

  addRankFigures(out, composeStats, figures, n, std::uint64_t(width) * height);
  out.result.kernel = scenes::RayTracer(frame, 0.0).kernelName();
  return out;
}

namespace {

/// Rank 0's film (C, A, T per pixel, floats as they are) on every rank.
core::Film broadcastFilm(const core::Film& film) {
  int size[2] = {film.width(), film.height()};
  MPI_Bcast(size, 2, MPI_INT, 0, MPI_COMM_WORLD);
  const std::size_t pixels = std::size_t(size[0]) * std::size_t(size[1]);
  if (pixels * 5 > std::size_t(std::numeric_limits<int>::max()))
    throw UnsupportedError("study: a " + std::to_string(size[0]) + "x" + std::to_string(size[1]) +
                           " reference exceeds one broadcast (2^31 floats)");
  std::vector<float> data(pixels * 5);
  if (rank() == 0)
    for (int y = 0; y < size[1]; ++y)
      for (int x = 0; x < size[0]; ++x) {
        float* p = data.data() + (std::size_t(y) * size[0] + x) * 5;
        const Vec4& c = film.rgba(x, y);
        p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = c.a, p[4] = film.transparency(x, y);
      }
  MPI_Bcast(data.data(), int(data.size()), MPI_FLOAT, 0, MPI_COMM_WORLD);
  if (rank() == 0) return film;
  core::Film out(size[0], size[1]);
  for (int y = 0; y < size[1]; ++y)
    for (int x = 0; x < size[0]; ++x) {
      const float* p = data.data() + (std::size_t(y) * size[0] + x) * 5;
      out.setPixel(x, y, Vec3(p[0], p[1], p[2]), p[3], p[4]);
    }
  return out;
}

}  // namespace

StudyProcesses studyProcesses() {
  StudyProcesses p;
  p.rank = rank();
  p.size = size();
  p.shareFlag = [](bool flag) {
    int v = flag ? 1 : 0;
    MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return v != 0;
  };
  p.shareFilm = broadcastFilm;
  p.renderShared = [](const SceneRenderer& renderer, const RenderOptions& options) {
    DistributedResult d = renderImageParallel(renderer, options);
    RenderResult r = std::move(d.result);
    r.film = broadcastFilm(r.film);
    return r;
  };
  p.gather = [](const std::string& text) {
    const int n = size(), me = rank();
    const int length = int(text.size());
    std::vector<int> lengths(me == 0 ? n : 0), displs(me == 0 ? n : 0);
    MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<char> all;
    if (me == 0) {
      std::size_t total = 0;
      for (int r = 0; r < n; ++r) {
        displs[r] = int(total);
        total += std::size_t(lengths[r]);
      }
      all.resize(std::max<std::size_t>(total, 1));
    }
    MPI_Gatherv(text.data(), length, MPI_CHAR, all.data(), lengths.data(), displs.data(), MPI_CHAR, 0,
                MPI_COMM_WORLD);
    std::vector<std::string> out;
    if (me == 0)
      for (int r = 0; r < n; ++r) out.emplace_back(all.data() + displs[r], std::size_t(lengths[r]));
    return out;
  };
  return p;
}

}  // namespace mfrt::tools::mpi
