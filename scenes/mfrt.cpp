// See mfrt.h. Everything here validates once and delegates: scenes go through the loader's
// checks (SceneDocument) or the same module constructors the loader uses (makeVolume,
// makeMesh), and rendering is Renderer's.
#include "scenes/mfrt.h"

#include <stdexcept>
#include <utility>

#include "core/triangle_mesh.h"
#include "scenes/json_reader.h"
#include "volume/volume.h"
#include "scenes/scene_loader.h"
#include "scenes/scene_patch.h"

#ifndef MFRT_VERSION
#define MFRT_VERSION "unknown"
#endif

namespace mfrt {

const char* version() { return MFRT_VERSION; }

namespace {

/// Index of the field `name` of `fields` (empty = 0), or SceneError.
int fieldIndex(const volume::Volume& fields, const std::string& name) {
  if (name.empty()) return 0;
  const auto i = fields.findField(name);
  if (!i) throw SceneError("makeVolume: the volume has no field '" + name + "'");
  return int(*i);
}

}  // namespace

scenes::VolumeDesc makeVolume(std::shared_ptr<const volume::Volume> fields,
                              const TransferFunction& tf, const std::string& field) {
  if (!fields) throw SceneError("makeVolume: null volume");
  scenes::VolumeDesc v;
  const int index = fieldIndex(*fields, field);
  try {
    volume::CascadedDecoder::Tables tables;
    tables[0] = volume::LookupTable::fromControlPoints(tf.lo, tf.hi, tf.color, tf.opacity, tf.bitWidth);
    v.classifier = std::make_shared<volume::VolumeClassifier>(
        *fields, std::make_shared<volume::CascadedDecoder>(std::move(tables)),
        std::array<int, 4>{index, -1, -1, -1}, volume::ClassificationOrder::InterpolateThenClassify);
  } catch (const std::invalid_argument& e) {
    throw SceneError(std::string("makeVolume: transfer function: ") + e.what());
  }
  v.source = "in-memory:" + fields->field(std::size_t(index)).source;
  v.fields = std::move(fields);
  return v;
}

scenes::VolumeDesc makeVolume(std::shared_ptr<const volume::Volume> fields,
                              std::shared_ptr<const volume::CascadedDecoder> decoder,
                              const std::array<std::string, volume::CascadedDecoder::kSlotCount>& slotFields,
                              volume::ClassificationOrder order) {
  if (!fields || !decoder) throw SceneError("makeVolume: null volume or decoder");
  std::array<int, volume::CascadedDecoder::kSlotCount> slots{};
  for (std::size_t s = 0; s < slots.size(); ++s) {
    slots[s] = volume::VolumeClassifier::kNoField;
    if (!slotFields[s].empty()) slots[s] = fieldIndex(*fields, slotFields[s]);
  }
  scenes::VolumeDesc v;
  try {
    v.classifier = std::make_shared<volume::VolumeClassifier>(*fields, std::move(decoder), slots, order);
  } catch (const std::invalid_argument& e) {
    throw SceneError(std::string("makeVolume: decoder: ") + e.what());
  }
  v.source = "in-memory";
  v.fields = std::move(fields);
  return v;
}

scenes::MeshInstance makeMesh(std::vector<Vec3> positions, std::vector<std::uint32_t> indices,
                              Vec3 color, std::vector<Vec3> normals, std::string name) {
  scenes::MeshInstance m;
  m.mesh.positions = std::move(positions);
  m.mesh.indices = std::move(indices);
  m.mesh.normals = std::move(normals);
  if (!m.mesh.normals.empty() && m.mesh.normals.size() != m.mesh.positions.size())
    throw SceneError(name + ": " + std::to_string(m.mesh.normals.size()) + " normals for " +
                     std::to_string(m.mesh.positions.size()) + " vertices");
  core::validateMesh(m.mesh, name);
  m.color = color;
  m.source = std::move(name);
  return m;
}

nlohmann::json statsToJson(const RenderStats& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const RenderStats::Counter& c : RenderStats::counters()) j[c.name] = s.*c.member;
  return j;
}

static_assert(kMaxSettingDepth == scenes::kMaxJsonDepth, "a setting nests as deep as a scene file");

Scene loadScene(const std::string& path, const std::vector<std::string>& settings,
                int samplesPerPixel) {
  return scenes::loadSceneWithSettings(path, settings, samplesPerPixel);
}

void checkRenderMemory(const Scene& scene) { scenes::checkRenderMemory(scene); }

nlohmann::json parseSettingValue(const std::string& text) { return scenes::parseSettingValue(text); }

std::string sampleCapWarning(const Scene& scene, int threads) {
  return scenes::sampleCapWarning(scene, threads);
}

// ---------------------------------------------------------------------------------------

SceneDocument SceneDocument::load(const std::string& path) {
  return SceneDocument(scenes::readSceneJson(path), path);
}

SceneDocument::SceneDocument(nlohmann::json root, std::string path)
    : m_root(std::move(root)), m_path(std::move(path)) {}

void SceneDocument::set(const std::string& key, const nlohmann::json& value) {
  scenes::applySetting(m_root, key, value);
}

void SceneDocument::setText(const std::string& key, const std::string& text) {
  set(key, scenes::parseSettingValue(text));
}

const nlohmann::json* SceneDocument::find(const std::string& key) const {
  return scenes::findSetting(m_root, key);
}

const nlohmann::json& SceneDocument::get(const std::string& key) const {
  const nlohmann::json* node = find(key);
  if (!node)
    throw SceneError(m_path + ": setting '" + key + "' is not set in the scene (its default applies)");
  return *node;
}

bool SceneDocument::has(const std::string& key) const { return find(key) != nullptr; }

Scene SceneDocument::parse() const { return scenes::parseScene(m_root.dump(), m_path); }

core::Camera SceneDocument::parseCamera() const {
  if (!m_root.contains("camera")) throw SceneError(m_path + ": /camera: missing required key 'camera'");
  return scenes::parseCameraObject(m_root.at("camera"), m_path);
}

scenes::IntegratorSettings SceneDocument::parseIntegrator() const {
  if (!m_root.contains("integrator")) return scenes::IntegratorSettings{};
  return scenes::parseIntegratorObject(m_root.at("integrator"), m_path);
}

// ---------------------------------------------------------------------------------------

SceneRenderer::SceneRenderer(Scene scene)
    : m_scene(std::make_unique<Scene>(std::move(scene))),
      m_renderer(std::make_unique<scenes::Renderer>(*m_scene)) {}

SceneRenderer SceneRenderer::fromFile(const std::string& path) {
  return SceneRenderer(scenes::loadScene(path));
}

SceneRenderer SceneRenderer::fromDocument(const SceneDocument& document) {
  return SceneRenderer(document.parse());
}

SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;
SceneRenderer& SceneRenderer::operator=(SceneRenderer&&) noexcept = default;
SceneRenderer::~SceneRenderer() = default;

double SceneRenderer::buildSeconds() const { return m_renderer->buildSeconds(); }

const scenes::SceneEffects& SceneRenderer::effects() const { return m_renderer->effects(); }

RenderResult SceneRenderer::render(const RenderOptions& options) const {
  return m_renderer->render(options);
}

TileResult SceneRenderer::renderTile(const TileRect& rect, float* rgbat, std::size_t rowStride,
                                     const RenderOptions& options) const {
  if (!rgbat) throw Error("renderTile: null output buffer");
  const std::size_t tileWidth = rect.x1 > rect.x0 ? std::size_t(rect.x1 - rect.x0) : 0;
  if (rowStride == 0) rowStride = tileWidth;
  if (rowStride < tileWidth)
    throw Error("renderTile: row stride " + std::to_string(rowStride) + " is below the tile width " +
                std::to_string(tileWidth));
  const RenderResult r = m_renderer->renderTile(rect, options);
  const core::Film& film = r.film;
  for (int y = 0; y < film.height(); ++y)
    for (int x = 0; x < film.width(); ++x) {
      float* p = rgbat + 5 * (std::size_t(y) * rowStride + std::size_t(x));
      const Vec4& c = film.rgba(x, y);
      p[0] = c.r;
      p[1] = c.g;
      p[2] = c.b;
      p[3] = c.a;
      p[4] = film.transparency(x, y);
    }
  return TileResult{r.stats, r.renderSeconds, r.cancelled};
}

}  // namespace mfrt
