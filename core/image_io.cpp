// image_writer.h's functions for a shared mfrt_core: forwarders into the image I/O module,
// opened on first use (core/image_io_impl.h). A static build links image_writer.cpp into
// mfrt_core itself, and here only says so (MFRT_IMAGE_IO_MODULE undefined).
#include "core/image_io.h"

#ifndef MFRT_IMAGE_IO_MODULE
namespace mfrt::core {
void preloadImageIo() {}
bool imageIoLoaded() { return true; }  // linked in
}  // namespace mfrt::core
#else

#include <dlfcn.h>

#include <filesystem>
#include <future>
#include <mutex>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/errors.h"
#include "core/image_io_impl.h"

namespace mfrt::core {
namespace {

using detail::ImageIoTable;
using TableFunction = const ImageIoTable* (*)();

/// Where libmfrt_core was loaded from: the module is installed beside it (build tree, install
/// prefix and the Python wheel's mfrt.libs alike).
std::string coreDirectory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&coreDirectory), &info) == 0 || info.dli_fname == nullptr) return {};
  return std::filesystem::path(info.dli_fname).parent_path().string();
}

const ImageIoTable* openModule() {
  std::vector<std::string> candidates;
  const std::string dir = coreDirectory();
  if (!dir.empty()) candidates.push_back((std::filesystem::path(dir) / detail::kImageIoModuleName).string());
  candidates.push_back(detail::kImageIoModuleName);  // LD_LIBRARY_PATH, RUNPATH, ld.so.cache
  std::string failures;
  for (const std::string& candidate : candidates) {
    // RTLD_LOCAL: OpenImageIO's symbols stay out of the process's global scope.
    void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      failures += "\n  " + (why ? std::string(why) : candidate + ": not loadable");
      continue;
    }
    const auto entry = reinterpret_cast<TableFunction>(dlsym(handle, detail::kImageIoEntryPoint));
    const ImageIoTable* table = entry ? entry() : nullptr;
    if (table == nullptr || table->version != ImageIoTable::kVersion) {
      failures += "\n  " + candidate + ": not an mfrt image I/O module of this version";
      continue;  // the handle stays open: closing a half-initialised library is riskier
    }
    return table;
  }
  throw IoError("cannot load mfrt's image I/O module (" + std::string(detail::kImageIoModuleName) +
                ", OpenImageIO), which reads and writes every image; tried:" + failures);
}

struct ModuleState {
  std::mutex mutex;
  std::shared_future<const ImageIoTable*> table;  // valid once a load started
};

ModuleState& state() {
  static ModuleState s;  // its future's last copy waits for a background load at exit
  return s;
}

const ImageIoTable& module() {
  std::shared_future<const ImageIoTable*> table;
  {
    ModuleState& s = state();
    std::lock_guard<std::mutex> lock(s.mutex);
    if (!s.table.valid()) s.table = std::async(std::launch::deferred, openModule).share();
    table = s.table;
  }
  return *table.get();  // rethrows the load's error to every caller
}

}  // namespace

void preloadImageIo() {
  // TBB opens libtbbmalloc and libirml with dlopen on its first parallel loop, and a dlopen
  // waits for the loader's lock, which the module's load holds for its whole 0.5 s: a scene
  // load's first parallel loop stalled behind it (the load phase of the vdb_render comparison
  // scene took 0.55 s, 0.15 s of it work). Let TBB open them first.
  tbb::parallel_for(0, 2, [](int) {});
  ModuleState& s = state();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.table.valid()) s.table = std::async(std::launch::async, openModule).share();
}

bool imageIoLoaded() {
  ModuleState& s = state();
  std::lock_guard<std::mutex> lock(s.mutex);
  return s.table.valid() && s.table.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

void writeImage(const Film& film, const std::string& path, const Vec3& background, const ImageMetadata& metadata,
                DisplayAlpha alpha) {
  module().writeImage(film, path, background, metadata, alpha);
}

ImageData readImage(const std::string& path) { return module().readImage(path); }

}  // namespace mfrt::core
#endif  // MFRT_IMAGE_IO_MODULE
