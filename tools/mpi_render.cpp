// See mpi_render.h. The only translation unit with MPI headers. Pixels travel as the floats
// the film holds (C, A, T and the AOVs), so placing them on rank 0 changes no bit; counters
// travel as the uint64 table of core/render_stats.h.
#include "tools/mpi_render.h"

#include <mpi.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "scenes/renderer.h"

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

}  // namespace mfrt::tools::mpi
