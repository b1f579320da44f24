// Python bindings for studies: a scene file whose settings are read and changed by their
// scene-file keys (mfrt::SceneDocument), rendered to NumPy arrays with the GIL released,
// statistics as dicts. The parsed scene and its Embree scenes are cached until the next
// set(), so a sweep re-parses only when a setting changed. mfrt errors become Python
// exceptions: mfrt.Error (RuntimeError) > mfrt.IoError, mfrt.SceneError, mfrt.UnsupportedError.
// For notebooks: volumes from NumPy arrays (mfrt.Volume.from_numpy: the arrays written as the
// grids of a .vdb, volume/dense_grids.h, that a scene reads through its validated file path),
// frames saved as images.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "core/image_writer.h"
#include "core/output_file.h"
#include "scenes/mfrt.h"
#include "volume/dense_grids.h"

namespace py = pybind11;
using nlohmann::json;

namespace {

/// Deepest nesting a setting may have: the scene file's limit (scenes/json_reader.h), so a
/// self-referencing list (a = [1]; a.append(a)) or 30000 nested lists end here, not in a
/// stack overflow.
constexpr int kMaxSettingDepth = mfrt::kMaxSettingDepth;

[[noreturn]] void settingError(const std::string& key, const std::string& where, const std::string& what) {
  throw mfrt::SceneError("Scene.set('" + key + "'): " + (where.empty() ? "" : where + ": ") + what);
}

json toJson(const py::handle& o, const std::string& key, const std::string& where, int depth) {
  if (depth > kMaxSettingDepth)
    settingError(key, where, "nested deeper than " + std::to_string(kMaxSettingDepth) +
                                 " levels (a list or dict that contains itself?)");
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) {
    // Python ints are unbounded; JSON numbers here are 64-bit.
    long long v = PyLong_AsLongLong(o.ptr());
    if (v == -1 && PyErr_Occurred()) {
      PyErr_Clear();
      const unsigned long long u = PyLong_AsUnsignedLongLong(o.ptr());
      if (u == (unsigned long long)-1 && PyErr_Occurred()) {
        PyErr_Clear();
        settingError(key, where, "the integer " + std::string(py::str(o)) +
                                     " is out of range (expected -2^63 .. 2^64-1)");
      }
      return u;
    }
    return v;
  }
  if (py::isinstance<py::float_>(o)) {
    const double d = o.cast<double>();
    if (!std::isfinite(d))
      settingError(key, where, std::string(py::str(o)) + " is not a finite number");
    return d;
  }
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    json j = json::object();
    for (const auto& kv : o.cast<py::dict>()) {
      const std::string k = py::str(kv.first).cast<std::string>();
      j[k] = toJson(kv.second, key, where + "/" + k, depth + 1);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    json j = json::array();
    std::size_t i = 0;
    for (const auto& v : o) j.push_back(toJson(v, key, where + "/" + std::to_string(i++), depth + 1));
    return j;
  }
  // NumPy scalars and arrays, and anything else with a JSON-like Python equivalent.
  if (py::hasattr(o, "tolist")) return toJson(o.attr("tolist")(), key, where, depth + 1);
  throw py::type_error("mfrt: cannot convert a " + std::string(py::str(o.get_type())) +
                       " to a scene setting");
}

py::object toPython(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<long long>());
    case json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list l;
      for (const json& v : j) l.append(toPython(v));
      return std::move(l);
    }
    case json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = toPython(v);
      return std::move(d);
    }
    default: return py::none();
  }
}

py::dict statsDict(const mfrt::RenderStats& s) {
  return toPython(mfrt::statsToJson(s)).cast<py::dict>();
}

/// One rendered frame as NumPy arrays (copied out of the film), and the film itself for save().
struct Frame {
  py::array_t<float> rgba;          ///< H x W x 4, premultiplied
  py::array_t<float> transparency;  ///< H x W, T
  py::dict aovs;                    ///< name -> H x W
  py::dict stats;
  double buildSeconds = 0.0, renderSeconds = 0.0;
  bool cancelled = false;
  std::shared_ptr<const mfrt::core::Film> film;
  mfrt::Vec3 background{0.0f};       ///< the scene's, for formats without alpha
  mfrt::core::DisplayAlpha alpha = mfrt::core::DisplayAlpha::Straight;  ///< the scene's output.alpha
  mfrt::core::ImageMetadata metadata;

  /// Writes the film as `mfrt render` does (format by extension: EXR float RGBA + T + AOVs,
  /// PNG 8-bit sRGB with straight alpha unless output.alpha is false); temporary file renamed
  /// at the end.
  void save(const std::string& path) const {
    py::gil_scoped_release nogil;
    mfrt::core::writeImage(*film, path, background, metadata, alpha);
  }
};

py::array_t<float> plane(const mfrt::core::Film& film, float (mfrt::core::Film::*get)(int, int) const) {
  py::array_t<float> a({film.height(), film.width()});
  auto v = a.mutable_unchecked<2>();
  for (int y = 0; y < film.height(); ++y)
    for (int x = 0; x < film.width(); ++x) v(y, x) = (film.*get)(x, y);
  return a;
}

Frame toFrame(mfrt::RenderResult&& r, const mfrt::Scene& scene) {
  const mfrt::core::Film& film = r.film;
  Frame f;
  f.rgba = py::array_t<float>({film.height(), film.width(), 4});
  static_assert(sizeof(mfrt::Vec4) == 4 * sizeof(float), "Vec4 must be four packed floats");
  std::memcpy(f.rgba.mutable_data(), film.rgbaBuffer().data(), film.rgbaBuffer().size() * sizeof(mfrt::Vec4));
  f.transparency = plane(film, &mfrt::core::Film::transparency);
  if (film.aovs().samples) f.aovs["samples"] = plane(film, &mfrt::core::Film::samples);
  if (film.aovs().subdivisions) f.aovs["subdivisions"] = plane(film, &mfrt::core::Film::subdivisions);
  if (film.aovs().depth) f.aovs["depth"] = plane(film, &mfrt::core::Film::depth);
  if (film.aovs().error) f.aovs["error"] = plane(film, &mfrt::core::Film::error);
  if (film.aovs().normal) {
    py::array_t<float> n({film.height(), film.width(), 3});
    auto v = n.mutable_unchecked<3>();
    for (int y = 0; y < film.height(); ++y)
      for (int x = 0; x < film.width(); ++x)
        for (int k = 0; k < 3; ++k) v(y, x, k) = film.normal(x, y)[k];
    f.aovs["normal"] = n;
  }
  f.stats = statsDict(r.stats);
  f.buildSeconds = r.buildSeconds;
  f.renderSeconds = r.renderSeconds;
  f.cancelled = r.cancelled;
  f.background = scene.background;
  f.alpha = scene.output.displayAlpha();
  f.metadata = mfrt::renderMetadata(scene, r);
  f.metadata.emplace_back("mfrt:writer", "mfrt Python module (Frame.save)");
  f.film = std::make_shared<const mfrt::core::Film>(std::move(r.film));
  return f;
}

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Host rays from N x 3 origins and directions and N tNear / tFar (None: 0 and +inf).
std::vector<mfrt::HostRay> hostRays(const DoubleArray& origins, const DoubleArray& directions,
                                    const py::object& tNear, const py::object& tFar) {
  if (origins.ndim() != 2 || origins.shape(1) != 3)
    throw py::value_error("origins: expected an N x 3 array");
  const py::ssize_t n = origins.shape(0);
  if (directions.ndim() != 2 || directions.shape(0) != n || directions.shape(1) != 3)
    throw py::value_error("directions: expected an N x 3 array, N = " + std::to_string(n) + " as origins");
  auto column = [n](const py::object& values, const char* name, double fallback) {
    std::vector<double> out(std::size_t(n), fallback);
    if (values.is_none()) return out;
    const DoubleArray a = DoubleArray::ensure(values);
    if (!a || a.ndim() != 1 || a.shape(0) != n)
      throw py::value_error(std::string(name) + ": expected N = " + std::to_string(n) + " numbers or None");
    std::memcpy(out.data(), a.data(), out.size() * sizeof(double));
    return out;
  };
  const std::vector<double> near = column(tNear, "t_near", 0.0);
  const std::vector<double> far = column(tFar, "t_far", std::numeric_limits<double>::infinity());
  std::vector<mfrt::HostRay> rays(static_cast<std::size_t>(n));
  auto o = origins.unchecked<2>();
  auto d = directions.unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i)
    rays[std::size_t(i)] = {{o(i, 0), o(i, 1), o(i, 2)}, {d(i, 0), d(i, 1), d(i, 2)},
                            near[std::size_t(i)], far[std::size_t(i)]};
  return rays;
}

mfrt::RayQueryOptions rayOptions(int threads, const py::object& objectToWorld) {
  if (threads < 0 || threads > 1024)
    throw py::value_error("threads=" + std::to_string(threads) + ": expected 0 (all cores) or 1 .. 1024");
  mfrt::RayQueryOptions options;
  options.threads = threads;
  if (!objectToWorld.is_none()) {
    const DoubleArray m = DoubleArray::ensure(objectToWorld);
    if (!m || m.ndim() != 2 || m.shape(0) != 4 || m.shape(1) != 4)
      throw py::value_error("object_to_world: expected a 4 x 4 array (row-major, column vectors)");
    mfrt::DMat4 t;
    auto v = m.unchecked<2>();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) t[c][r] = v(r, c);  // glm is column-major
    options.placement = mfrt::HostTransform(t);
  }
  return options;
}

/// A multi-field volume from NumPy arrays, kept as C-contiguous float32 / int32 copies (or the
/// caller's arrays when they are already so) and written as the grids of one .vdb by save().
/// Index (i, j, k) is array[i, j, k]: the first axis is x. Voxels equal to the background stay
/// inactive, as in `mfrt convert`. Immutable after creation.
class PyVolume {
 public:
  static PyVolume fromNumpy(const py::object& fields, const py::object& spacing,
                            const py::object& origin, double background) {
    PyVolume v;
    v.m_spacing = vec3Argument(spacing, "spacing", true);
    v.m_origin = vec3Argument(origin, "origin", false);
    if (!std::isfinite(background)) throw py::value_error("Volume.from_numpy: background must be finite");
    if (std::abs(background) > double(std::numeric_limits<float>::max()))  // compared as float below
      throw py::value_error("Volume.from_numpy: background must lie within the float range");
    v.m_background = background;
    std::vector<std::pair<std::string, py::object>> items;
    if (py::isinstance<py::dict>(fields)) {
      for (const auto& kv : fields.cast<py::dict>()) {
        if (!py::isinstance<py::str>(kv.first))
          throw py::type_error("Volume.from_numpy: field names must be strings");
        items.emplace_back(kv.first.cast<std::string>(), py::reinterpret_borrow<py::object>(kv.second));
      }
    } else {
      items.emplace_back("density", fields);
    }
    if (items.empty()) throw py::value_error("Volume.from_numpy: no fields (an empty dict)");
    for (const auto& [name, object] : items) {
      if (name.empty()) throw py::value_error("Volume.from_numpy: a field name is empty");
      v.addField(name, object);
    }
    return v;
  }

  py::list fields() const {
    py::list l;
    for (const Field& f : m_fields) l.append(f.name);
    return l;
  }
  py::tuple shape() const { return py::make_tuple(m_shape[0], m_shape[1], m_shape[2]); }
  py::tuple spacing() const { return py::make_tuple(m_spacing.x, m_spacing.y, m_spacing.z); }
  py::tuple origin() const { return py::make_tuple(m_origin.x, m_origin.y, m_origin.z); }
  py::dict activeVoxels() const {
    py::dict d;
    for (const Field& f : m_fields) d[py::str(f.name)] = f.active;
    return d;
  }

  /// Writes every field, in order, as the grids of one .vdb (temporary file renamed at the end).
  void save(const std::string& path) const {
    if (std::filesystem::path(path).extension() != ".vdb")
      throw mfrt::UnsupportedError("Volume.save: " + path + ": expected a .vdb path");
    std::vector<mfrt::volume::DenseField> dense;
    for (const Field& f : m_fields) {
      mfrt::volume::DenseField d;
      d.name = f.name;
      if (f.isFloat) d.floats = static_cast<const float*>(f.data.data());
      else d.ints = static_cast<const std::int32_t*>(f.data.data());
      dense.push_back(d);
    }
    const mfrt::IVec3 dims{int(m_shape[0]), int(m_shape[1]), int(m_shape[2])};
    py::gil_scoped_release nogil;  // the arrays are ours and immutable
    mfrt::volume::writeDenseFieldsVdb(dense, dims, m_spacing, m_origin, m_background, path,
                                      "mfrt Python module (Volume.from_numpy)");
  }

 private:
  struct Field {
    std::string name;
    py::array data;  ///< C-contiguous float32 or int32
    bool isFloat = true;
    std::uint64_t active = 0;
  };

  static mfrt::DVec3 vec3Argument(const py::object& o, const char* what, bool positive) {
    mfrt::DVec3 v(0.0);
    if (py::isinstance<py::float_>(o) || py::isinstance<py::int_>(o)) {
      v = mfrt::DVec3(o.cast<double>());
    } else {
      std::vector<double> seq;
      try {  // None, a dict or a string: name the argument, not pybind11's "Unable to cast"
        seq = o.cast<std::vector<double>>();
      } catch (const py::cast_error&) {
        throw py::type_error(std::string("Volume.from_numpy: ") + what +
                             " must be a number or 3 numbers (x, y, z), got " + std::string(py::repr(o)));
      }
      if (seq.size() != 3)
        throw py::value_error(std::string("Volume.from_numpy: ") + what + " must be a number or 3 numbers (x, y, z)");
      v = mfrt::DVec3(seq[0], seq[1], seq[2]);
    }
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(v[a]) || (positive && v[a] <= 0.0))
        throw py::value_error(std::string("Volume.from_numpy: ") + what + " must be finite" +
                              (positive ? " and > 0" : "") + ", got " + std::string(py::str(o)));
    return v;
  }

  void addField(const std::string& name, const py::object& object) {
    const std::string where = "Volume.from_numpy: field '" + name + "': ";
    for (const Field& f : m_fields)
      if (f.name == name) throw py::value_error(where + "given twice");
    py::array a = py::array::ensure(object);
    if (!a) throw py::type_error(where + "expected a NumPy array (or something numpy.asarray takes)");
    if (a.ndim() != 3) throw py::value_error(where + "expected a 3-D array, got " + std::to_string(a.ndim()) + "-D");
    const std::array<py::ssize_t, 3> s{a.shape(0), a.shape(1), a.shape(2)};
    for (py::ssize_t n : s)
      if (n < 1 || n > (py::ssize_t(1) << 30)) throw py::value_error(where + "every axis needs 1 .. 2^30 voxels");
    if (m_fields.empty()) m_shape = s;
    else if (s != m_shape)
      throw py::value_error(where + "shape (" + std::to_string(s[0]) + ", " + std::to_string(s[1]) + ", " +
                            std::to_string(s[2]) + ") differs from the first field's (" + std::to_string(m_shape[0]) +
                            ", " + std::to_string(m_shape[1]) + ", " + std::to_string(m_shape[2]) +
                            "); the fields of one volume share one grid");
    Field f;
    f.name = name;
    const char kind = a.dtype().kind();
    if (kind == 'f') {
      auto data = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
      std::size_t bad = 0;
      const float* p = data.data();
      for (py::ssize_t i = 0; i < data.size(); ++i) {
        bad += !std::isfinite(p[i]);
        f.active += p[i] != float(m_background);
      }
      if (bad) throw py::value_error(where + std::to_string(bad) + " voxels are NaN or infinite (or beyond float range)");
      f.data = data;
    } else if (kind == 'i' || kind == 'u' || kind == 'b') {
      if (kind != 'b') {
        const py::object lo = py::int_(a.attr("min")()), hi = py::int_(a.attr("max")());
        const py::int_ i32lo(std::numeric_limits<std::int32_t>::min()), i32hi(std::numeric_limits<std::int32_t>::max());
        if (lo < i32lo || hi > i32hi)
          throw py::value_error(where + "integer values " + std::string(py::str(lo)) + " .. " +
                                std::string(py::str(hi)) + " do not fit int32 (pass the array as float32)");
      }
      if (m_background != std::floor(m_background) || std::abs(m_background) > 2147483647.0)
        throw py::value_error(where + "an integer field needs an integer background");
      auto data = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>::ensure(a);
      const std::int32_t* p = data.data();
      for (py::ssize_t i = 0; i < data.size(); ++i) f.active += p[i] != std::int32_t(m_background);
      f.data = data;
      f.isFloat = false;
    } else {
      throw py::type_error(where + "unsupported dtype " + std::string(py::str(a.dtype())) +
                           " (expected a float, integer or bool array)");
    }
    // Our own copy when the caller's array was already contiguous float32/int32: a later change
    // to their array must not reach a volume already handed to a scene.
    if (f.data.ptr() == a.ptr()) f.data = py::array(f.data.dtype(), f.data.request().shape, f.data.data());
    m_fields.push_back(std::move(f));
  }

  std::vector<Field> m_fields;
  std::array<py::ssize_t, 3> m_shape{0, 0, 0};
  mfrt::DVec3 m_spacing{1.0}, m_origin{0.0};
  double m_background = 0.0;
};

/// A scene file with settings by key; the built renderer is cached until the next set().
class PyScene {
 public:
  explicit PyScene(const std::string& path) : m_doc(mfrt::SceneDocument::load(path)) {}
  PyScene(const PyScene&) = delete;
  PyScene& operator=(const PyScene&) = delete;
  ~PyScene() {
    std::error_code ec;
    if (!m_tempFolder.empty()) std::filesystem::remove_all(m_tempFolder, ec);
  }

  /// The scene's volume.file becomes `volume` written as a .vdb: to `path`, or (None) to a
  /// file of this Scene's own temporary folder, removed with the Scene. The scene file's
  /// grid names, decoder and transfer function then read the volume's fields by name.
  void setVolume(const PyVolume& volume, const py::object& path) {
    std::string file;
    if (path.is_none()) {
      if (m_tempFolder.empty()) {
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        const std::filesystem::path dir = std::filesystem::temp_directory_path() /
            ("mfrt-py-" + std::to_string(::getpid()) + "-" + std::to_string(stamp));
        std::filesystem::create_directories(dir);
        m_tempFolder = dir.string();
      }
      file = m_tempFolder + "/volume" + std::to_string(m_volumeCount++) + ".vdb";
    } else {
      file = std::filesystem::absolute(py::str(path).cast<std::string>()).string();
    }
    volume.save(file);
    m_doc.set("volume.file", file);
    m_renderer.reset();
  }

  void set(const std::string& key, const py::handle& value) {
    m_doc.set(key, toJson(value, key, "", 0));
    m_renderer.reset();
  }
  py::object get(const std::string& key) const {
    if (!m_doc.has(key)) throw py::key_error(key + " (not set in the scene file; its default applies)");
    return toPython(m_doc.get(key));
  }
  bool has(const std::string& key) const { return m_doc.has(key); }
  py::object settings() const { return toPython(m_doc.json()); }
  const std::string& path() const { return m_doc.path(); }

  /// Parses and builds now (fails here rather than at render()).
  std::shared_ptr<const mfrt::SceneRenderer> build() {
    if (m_renderer) return m_renderer;
    const mfrt::SceneDocument doc = m_doc;  // copied under the GIL
    std::shared_ptr<const mfrt::SceneRenderer> r;
    {
      py::gil_scoped_release nogil;
      r = std::make_shared<const mfrt::SceneRenderer>(mfrt::SceneRenderer::fromDocument(doc));
    }
    m_renderer = r;
    return r;
  }

  py::tuple resolution() {
    const auto r = build();
    return py::make_tuple(r->width(), r->height());
  }

  Frame render(int threads, int tileSize, py::object progress, py::object cancel,
               double referenceTolerance) {
    // The renderer would take threads < 0 as "all" and tile_size <= 0 as 16: refuse instead.
    if (threads < 0 || threads > 1024)
      throw py::value_error("Scene.render(threads=" + std::to_string(threads) +
                            "): expected 0 (all cores) or 1 .. 1024 worker threads");
    if (tileSize < 1 || tileSize > 4096)
      throw py::value_error("Scene.render(tile_size=" + std::to_string(tileSize) +
                            "): expected 1 .. 4096 pixels per tile edge");
    if (!std::isfinite(referenceTolerance) || referenceTolerance < 0.0)
      throw py::value_error("Scene.render(reference_tolerance=" + std::to_string(referenceTolerance) +
                            "): expected a finite number >= 0");
    const auto renderer = build();
    mfrt::RenderOptions options;
    options.threads = threads;
    options.tileSize = tileSize;
    options.referenceTolerance = referenceTolerance;
    // Python callbacks run on TBB workers: take the GIL, and turn a Python exception into a
    // cancelled frame whose exception is re-raised here, on the calling thread.
    std::mutex errorMutex;
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    auto guard = [&](auto&& call) {
      py::gil_scoped_acquire gil;
      try {
        return call();
      } catch (...) {
        std::lock_guard<std::mutex> lock(errorMutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
      return decltype(call())();
    };
    if (!progress.is_none())
      options.progress = [&](double fraction) {
        if (!failed) guard([&] { progress(fraction); });
      };
    options.cancel = [&]() -> bool {
      if (failed) return true;
      if (cancel.is_none()) return false;
      return guard([&] { return py::bool_(cancel()).cast<bool>(); });
    };
    if (cancel.is_none() && progress.is_none()) options.cancel = {};
    mfrt::RenderResult result = [&] {
      py::gil_scoped_release nogil;
      return renderer->render(options);
    }();
    if (error) std::rethrow_exception(error);
    return toFrame(std::move(result), renderer->scene());
  }

  /// The host-ray API on NumPy arrays: the volume over each ray's [t_near, t_far].
  py::dict traceRays(const DoubleArray& origins, const DoubleArray& directions, const py::object& tNear,
                     const py::object& tFar, int threads, const py::object& objectToWorld) {
    const std::vector<mfrt::HostRay> rays = hostRays(origins, directions, tNear, tFar);
    const mfrt::RayQueryOptions options = rayOptions(threads, objectToWorld);
    const auto renderer = build();
    std::vector<mfrt::VolumeSegment> out(rays.size());
    mfrt::RenderStats stats;
    {
      py::gil_scoped_release nogil;
      stats = renderer->traceRays(rays.data(), rays.size(), out.data(), options);
    }
    const py::ssize_t n = py::ssize_t(rays.size());
    py::array_t<double> color({n, py::ssize_t(3)}), t(n), logT(n);
    py::array_t<std::uint64_t> samples(n);
    auto c = color.mutable_unchecked<2>();
    auto tv = t.mutable_unchecked<1>(), lv = logT.mutable_unchecked<1>();
    auto sv = samples.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) {
      const mfrt::VolumeSegment& s = out[std::size_t(i)];
      for (int k = 0; k < 3; ++k) c(i, k) = s.color[k];
      tv(i) = s.transparency;
      lv(i) = s.logTransparency;
      sv(i) = s.samples;
    }
    py::dict d;
    d["color"] = color;
    d["T"] = t;
    d["log_T"] = logT;
    d["samples"] = samples;
    d["stats"] = statsDict(stats);
    return d;
  }

  py::array_t<double> transmittance(const DoubleArray& origins, const DoubleArray& directions,
                                    const py::object& tNear, const py::object& tFar, int threads,
                                    const py::object& objectToWorld) {
    const std::vector<mfrt::HostRay> rays = hostRays(origins, directions, tNear, tFar);
    const mfrt::RayQueryOptions options = rayOptions(threads, objectToWorld);
    const auto renderer = build();
    std::vector<double> out(rays.size());
    {
      py::gil_scoped_release nogil;
      renderer->transmittance(rays.data(), rays.size(), out.data(), options);
    }
    py::array_t<double> t(py::ssize_t(out.size()));
    std::memcpy(t.mutable_data(), out.data(), out.size() * sizeof(double));
    return t;
  }

  /// The camera's ray through each pixel centre, row-major: (origins, directions), H*W x 3.
  py::tuple cameraRays() {
    const auto renderer = build();
    const mfrt::core::Camera& camera = renderer->scene().camera;
    const py::ssize_t n = py::ssize_t(camera.width()) * camera.height();
    py::array_t<double> o({n, py::ssize_t(3)}), d({n, py::ssize_t(3)});
    auto ov = o.mutable_unchecked<2>(), dv = d.mutable_unchecked<2>();
    for (int y = 0; y < camera.height(); ++y)
      for (int x = 0; x < camera.width(); ++x) {
        const mfrt::core::Ray r = camera.generateRay(x + 0.5, y + 0.5);
        const py::ssize_t i = py::ssize_t(y) * camera.width() + x;
        for (int k = 0; k < 3; ++k) {
          ov(i, k) = r.origin[k];
          dv(i, k) = r.direction[k];
        }
      }
    return py::make_tuple(o, d);
  }

 private:
  mfrt::SceneDocument m_doc;
  std::shared_ptr<const mfrt::SceneRenderer> m_renderer;
  std::string m_tempFolder;  ///< set_volume()'s files when no path was given
  int m_volumeCount = 0;
};

}  // namespace

PYBIND11_MODULE(mfrt, m) {
  m.doc() = "mfrt: multi-field, multi-resolution volume ray tracing (docs/embedding.md)";
  m.attr("__version__") = mfrt::version();
  m.def("counters", [] {
    py::dict d;
    for (const mfrt::RenderStats::Counter& c : mfrt::RenderStats::counters()) d[c.name] = c.meaning;
    return d;
  }, "dict of every work counter of Frame.stats (and mfrt render --stats) -> its meaning");
  // pybind11's NumPy API and the float32 dtype live in function-local statics, first
  // initialised inside array_t<float>(): two threads converting their first frames at once
  // deadlocked (one holding the GIL in the static's guard, the other importing numpy with
  // the guard held and waiting for the GIL). Initialise them here, under the import lock.
  {
    py::array_t<float> warm(std::vector<py::ssize_t>{1});
    (void)warm.mutable_data();
    (void)py::dtype::of<float>();
  }

  static py::exception<mfrt::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<mfrt::IoError> ioError(m, "IoError", error.ptr());
  static py::exception<mfrt::SceneError> sceneError(m, "SceneError", error.ptr());
  static py::exception<mfrt::UnsupportedError> unsupportedError(m, "UnsupportedError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const mfrt::IoError& e) {
      ioError(e.what());
    } catch (const mfrt::SceneError& e) {
      sceneError(e.what());
    } catch (const mfrt::UnsupportedError& e) {
      unsupportedError(e.what());
    } catch (const mfrt::Error& e) {
      error(e.what());
    }
  });

  py::class_<Frame>(m, "Frame", "A rendered frame; arrays are row 0 at the top.")
      .def_readonly("rgba", &Frame::rgba, "H x W x 4 float32, premultiplied RGBA")
      .def_readonly("T", &Frame::transparency, "H x W float32, transparency left")
      .def_readonly("aovs", &Frame::aovs, "dict: AOV name ('samples', 'subdivisions', 'depth') -> H x W float32; 'normal' -> H x W x 3")
      .def_readonly("stats", &Frame::stats, "dict of work counters (the keys of mfrt render --stats)")
      .def_readonly("build_seconds", &Frame::buildSeconds)
      .def_readonly("render_seconds", &Frame::renderSeconds)
      .def_readonly("cancelled", &Frame::cancelled, "True when cancel() stopped the frame")
      .def("save", &Frame::save, py::arg("path"),
           "Write the frame as mfrt render does, format by extension: .exr (float premultiplied "
           "RGBA, T and the AOVs) or .png (8-bit sRGB over the scene's background)");

  py::class_<PyVolume>(m, "Volume",
                       "A multi-field volume from NumPy arrays (one OpenVDB grid per field, one "
                       "shared index-to-world transform); use it with Scene.set_volume or save it")
      .def_static("from_numpy", &PyVolume::fromNumpy, py::arg("fields"), py::arg("spacing") = 1.0,
                  py::arg("origin") = py::make_tuple(0.0, 0.0, 0.0), py::arg("background") = 0.0,
                  "fields: a 3-D array (the field 'density') or a dict name -> 3-D array, all of one "
                  "shape, indexed [x, y, z]. Float arrays give float grids, integer and bool arrays "
                  "int32 grids. spacing: voxel edge lengths (a number or (x, y, z)); origin: world "
                  "centre of voxel (0, 0, 0). Voxels equal to background stay inactive.")
      .def_property_readonly("fields", &PyVolume::fields, "field (grid) names, in order")
      .def_property_readonly("shape", &PyVolume::shape, "(x, y, z) voxels")
      .def_property_readonly("spacing", &PyVolume::spacing)
      .def_property_readonly("origin", &PyVolume::origin)
      .def_property_readonly("active_voxels", &PyVolume::activeVoxels, "dict: field -> active voxel count")
      .def("save", &PyVolume::save, py::arg("path"), "Write every field as a grid of one .vdb file");

  py::class_<PyScene>(m, "Scene", "A scene file whose settings are changed by their scene-file keys.")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("set", &PyScene::set, py::arg("key"), py::arg("value"),
           "Set a setting by dotted key, e.g. set('integrator.step', 0.25); validated at the next build/render")
      .def("get", &PyScene::get, py::arg("key"), "Value at a dotted key; KeyError when the file does not set it")
      .def("has", &PyScene::has, py::arg("key"))
      .def_property_readonly("settings", &PyScene::settings, "The whole scene JSON as dicts and lists")
      .def_property_readonly("path", &PyScene::path)
      .def_property_readonly("resolution", &PyScene::resolution, "(width, height) in pixels")
      .def("set_volume", &PyScene::setVolume, py::arg("volume"), py::arg("path") = py::none(),
           "Make `volume` (mfrt.Volume) the scene's volume file: written as a .vdb to `path`, or "
           "to a temporary file removed with the Scene; the scene's grid names pick its fields")
      .def("build", [](PyScene& s) { s.build(); }, "Parse and build now (raises on bad settings)")
      .def("render", &PyScene::render, py::arg("threads") = 0, py::arg("tile_size") = 16,
           py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
           py::arg("reference_tolerance") = 0.0,
           "Render a frame with the GIL released. progress(fraction) and cancel() -> bool are "
           "called from worker threads; a cancelled frame has cancelled=True.")
      .def("trace_rays", &PyScene::traceRays, py::arg("origins"), py::arg("directions"),
           py::arg("t_near") = py::none(), py::arg("t_far") = py::none(), py::arg("threads") = 0,
           py::arg("object_to_world") = py::none(),
           "The volume along your own rays (N x 3 origins and directions, N t_near / t_far; None: "
           "0 / inf) with the GIL released: dict of 'color' (N x 3 premultiplied), 'T', 'log_T', "
           "'samples' and 'stats'; bit-identical to the same rays in a frame")
      .def("transmittance", &PyScene::transmittance, py::arg("origins"), py::arg("directions"),
           py::arg("t_near") = py::none(), py::arg("t_far") = py::none(), py::arg("threads") = 0,
           py::arg("object_to_world") = py::none(),
           "The volume's transparency along each ray, marched as mfrt's shadow rays: N float64")
      .def("camera_rays", &PyScene::cameraRays,
           "(origins, directions): the camera ray through each pixel centre, row-major, H*W x 3");
}
