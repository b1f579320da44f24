// The embedding API: what a program needs to render with mfrt without the CLI — build a
// scene in code (volume, meshes from arrays, transfer function or full decoder, camera,
// settings) or load a scene file and change its settings by key, then render a frame or
// one tile into the caller's buffer, or integrate the volume along the caller's own rays
// (host_rays.h: mfrt as the volume integrator of another renderer). A thin layer over Scene and Renderer, which stay
// usable directly; volumes from in-memory OpenVDB grids: volume/openvdb_interop.h.
// Errors are exceptions from core/errors.h (IoError, SceneError, UnsupportedError).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "core/film.h"
#include "core/parallel.h"
#include "core/render_stats.h"
#include "scenes/host_rays.h"
#include "scenes/render_metadata.h"
#include "scenes/renderer.h"
#include "scenes/scene.h"
#include "volume/cascaded_decoder.h"
#include "volume/volume_classifier.h"  // ClassificationOrder
#include "volume/lookup_table.h"

namespace mfrt::volume {
class Volume;  // volume/volume.h (its fields: FieldInfo) for programs that read it
}  // namespace mfrt::volume

namespace mfrt {

using core::RenderStats;
using core::TileRect;
using scenes::RenderOptions;
using scenes::RenderResult;
using scenes::Scene;
/// Image metadata of a frame (camera matrices, render time, version, typed settings).
using scenes::renderMetadata;

/// Library version (the CMake project version), e.g. "0.1.0".
const char* version();

/// A single-field transfer function, as the scene file's volume "transferFunction":
/// piecewise-linear straight colour and opacity over field values [lo, hi]; opacity is per
/// opacity unit (integrator.opacityUnit, default one voxel).
struct TransferFunction {
  double lo = 0.0, hi = 1.0;  ///< field values mapped to the table's ends
  std::vector<volume::LookupTable::ColorPoint> color;      ///< sorted by value, non-empty
  std::vector<volume::LookupTable::OpacityPoint> opacity;  ///< sorted by value, non-empty
  int bitWidth = volume::LookupTable::kDefaultControlPointBitWidth;  ///< 2^w table entries
};

/// The volume of a scene: field `field` of `fields` (empty = the first) through `tf`,
/// interpolated then classified. Throws SceneError.
scenes::VolumeDesc makeVolume(std::shared_ptr<const volume::Volume> fields,
                              const TransferFunction& tf, const std::string& field = {});

/// The volume of a scene classified by the cascaded decoder of eq. (1): slotFields[i] names
/// the field read into slot i, empty exactly where the decoder has no table. Throws SceneError.
scenes::VolumeDesc makeVolume(std::shared_ptr<const volume::Volume> fields,
                              std::shared_ptr<const volume::CascadedDecoder> decoder,
                              const std::array<std::string, volume::CascadedDecoder::kSlotCount>& slotFields,
                              volume::ClassificationOrder order);

/// A mesh from arrays: world-space positions, three indices per triangle, optional
/// per-vertex normals. Validated here (SceneError naming `name`), as the loader does.
scenes::MeshInstance makeMesh(std::vector<Vec3> positions, std::vector<std::uint32_t> indices,
                              Vec3 color = Vec3(0.8f), std::vector<Vec3> normals = {},
                              std::string name = "mesh");

/// A frame's work counters as JSON: every counter of core/render_stats.h's table by its
/// name; the same object is `counts` in `mfrt render --stats` and `Frame.stats` in Python.
nlohmann::json statsToJson(const RenderStats& stats);

/// Loads the scene file `path` with "KEY=VALUE" overrides (`mfrt render --set`) applied to its
/// JSON first, so they are validated like the file; `samplesPerPixel` N > 0 is `--spp N`
/// (N = n x n rays in every pixel with the scene's kernel). Throws IoError / SceneError.
Scene loadScene(const std::string& path, const std::vector<std::string>& settings = {},
                int samplesPerPixel = 0);
/// Throws when rendering `scene` needs more memory than is available (core::requireMemory):
/// the loader checks it; check again after changing the camera's resolution.
void checkRenderMemory(const Scene& scene);
/// Non-empty when the scene's step makes rays need more samples than integrator.maxSamplesPerRay:
/// the warning text (`threads` 0 = all cores, for the time estimate).
std::string sampleCapWarning(const Scene& scene, int threads);

/// A setting value from command-line text, as `mfrt render --set` reads it: JSON when it
/// parses (numbers, arrays, true/false, quoted strings), else the text as a string.
nlohmann::json parseSettingValue(const std::string& text);

/// Deepest array/object nesting a setting value may have (the scene file's limit).
constexpr int kMaxSettingDepth = 64;

/// A scene file's JSON whose settings are read and changed by their scene-file keys
/// ("integrator.step", "camera.resolution", "meshes.0.color"); parse() runs the patched
/// JSON through the file loader, so a bad value fails there exactly as in a file, with the
/// JSON pointer in the message. Not thread-safe; copies are independent.
class SceneDocument {
 public:
  /// Reads `path` (comments allowed). Throws IoError / SceneError.
  static SceneDocument load(const std::string& path);
  /// A document from JSON; relative paths inside resolve from `path`'s folder.
  SceneDocument(nlohmann::json root, std::string path);

  /// Sets `key` to `value` (applySetting: creates missing objects). Throws SceneError on a
  /// key that walks into a non-container or past an array's end.
  void set(const std::string& key, const nlohmann::json& value);
  /// Sets `key` from command-line text ("0.25", "[64,48]", "mixed"), like `mfrt render --set`.
  void setText(const std::string& key, const std::string& text);
  /// The value at `key`. Throws SceneError when the file does not set it (its default applies).
  const nlohmann::json& get(const std::string& key) const;
  /// True when the file sets `key`.
  bool has(const std::string& key) const;

  const nlohmann::json& json() const { return m_root; }
  const std::string& path() const { return m_path; }
  /// Loads the scene (volumes, meshes) from the current JSON. Throws IoError / SceneError.
  Scene parse() const;
  /// The camera alone, read and validated as parse() reads it, loading nothing else.
  core::Camera parseCamera() const;
  /// The integrator settings alone (defaults when the file has no "integrator"), likewise.
  scenes::IntegratorSettings parseIntegrator() const;

 private:
  const nlohmann::json* find(const std::string& key) const;
  nlohmann::json m_root;
  std::string m_path;
};

/// Result of rendering one tile into a caller's buffer.
struct TileResult {
  RenderStats stats;
  double seconds = 0.0;    ///< wall time of the tile
  bool cancelled = false;  ///< RenderOptions::cancel stopped it; see RenderResult::cancelled
};

/// A scene that owns its acceleration structures, ready to render repeatedly. render() and
/// renderTile() are const and may run concurrently, on one SceneRenderer or on several,
/// from any threads. Each call uses its own TBB arena of RenderOptions::threads threads.
class SceneRenderer {
 public:
  /// Takes the scene and builds its Embree geometry. Throws mfrt::Error on failure.
  explicit SceneRenderer(Scene scene);
  /// Loads a scene file, or a SceneDocument with changed settings, and builds it.
  static SceneRenderer fromFile(const std::string& path);
  static SceneRenderer fromDocument(const SceneDocument& document);
  SceneRenderer(SceneRenderer&&) noexcept;
  SceneRenderer& operator=(SceneRenderer&&) noexcept;
  ~SceneRenderer();

  const Scene& scene() const { return *m_scene; }
  int width() const { return m_scene->camera.width(); }   ///< image pixels
  int height() const { return m_scene->camera.height(); }  ///< image pixels
  /// Seconds spent building the Embree scenes.
  double buildSeconds() const;
  /// The effects the scene uses (scenes/effects.h), as the renderer derived them.
  const scenes::SceneEffects& effects() const;

  /// The whole frame (film of width() x height(), premultiplied RGBA, T and AOVs).
  RenderResult render(const RenderOptions& options = {}) const;
  /// The pixels of `rect` (image pixels [x0, x1) x [y0, y1)) into `rgbat`: 5 floats per
  /// pixel, premultiplied R, G, B, A, then T; rows of `rowStride` pixels (0 = the rect's
  /// width); rgbat[0..4] is image pixel (x0, y0). Bit-identical to the same pixels of
  /// render(). When cancelled, skipped pixels are written cleared (C = 0, A = 0, T = 1).
  /// Throws mfrt::Error for a rect outside the image.
  TileResult renderTile(const TileRect& rect, float* rgbat, std::size_t rowStride = 0,
                        const RenderOptions& options = {}) const;

  /// The host-ray API (host_rays.h): out[i] = the volume over rays[i]'s [tNear, tFar] (host
  /// world space, RayQueryOptions::placement), bit-identical to the same ray's volume in a
  /// frame; the scene's meshes are not asked. Any batch size, from any number of threads at
  /// once; options.threads workers for this batch. Returns the batch's work counters. Throws
  /// SceneError naming the first invalid ray before writing anything. A thread that calls
  /// often keeps a HostRayTracer instead (no per-call set-up).
  RenderStats traceRays(const HostRay* rays, std::size_t count, VolumeSegment* out,
                        const RayQueryOptions& options = {}) const;
  /// out[i] = the volume's transparency over rays[i]'s [tNear, tFar], marched as mfrt's shadow
  /// rays are (HostRayTracer::transmittance): the host's shadow rays through the volume.
  RenderStats transmittance(const HostRay* rays, std::size_t count, double* out,
                            const RayQueryOptions& options = {}) const;

  /// The renderer underneath (scenes/renderer.h), for HostRayTracer and in-tree tools.
  const scenes::Renderer& renderer() const { return *m_renderer; }

 private:
  std::unique_ptr<Scene> m_scene;  // heap: the Renderer keeps a reference to it
  std::unique_ptr<scenes::Renderer> m_renderer;
};

}  // namespace mfrt
