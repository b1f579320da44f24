// See memory_budget.h.
#include "core/memory_budget.h"

#include <sys/resource.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/errors.h"

namespace mfrt::core {
namespace {

std::atomic<std::uint64_t> g_limit{0};

std::uint64_t availableMemory() {
  std::uint64_t bytes = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") {
      bytes = kib * 1024;
      break;
    }
  struct rlimit rl {};
  if (::getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
      (bytes == 0 || std::uint64_t(rl.rlim_cur) < bytes))
    bytes = std::uint64_t(rl.rlim_cur);
  std::ifstream cgroup("/sys/fs/cgroup/memory.max");
  std::string max;
  if (cgroup >> max && max != "max") {
    const std::uint64_t c = std::strtoull(max.c_str(), nullptr, 10);
    if (c > 0 && (bytes == 0 || c < bytes)) bytes = c;
  }
  return bytes;  // 0: unknown (no check)
}

}  // namespace

void setMemoryLimit(std::uint64_t bytes) { g_limit.store(bytes); }

std::uint64_t memoryLimit(std::string* source) {
  const std::uint64_t set = g_limit.load();
  if (set > 0) {
    if (source) *source = "--max-memory";
    return set;
  }
  if (source) *source = "available memory";
  return availableMemory();
}

std::string formatBytes(double bytes) {
  char buf[48];
  if (bytes >= 1024.0 * 1024.0 * 1024.0) std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  else if (bytes >= 1024.0 * 1024.0) std::snprintf(buf, sizeof buf, "%.0f MiB", bytes / (1024.0 * 1024.0));
  else if (bytes >= 1024.0) std::snprintf(buf, sizeof buf, "%.0f KiB", bytes / 1024.0);
  else std::snprintf(buf, sizeof buf, "%.0f B", bytes);
  return buf;
}

void requireMemory(double bytes, const std::string& what) {
  std::string source;
  const std::uint64_t limit = memoryLimit(&source);
  if (limit == 0 || !(bytes > double(limit))) return;
  throw UnsupportedError(what + " needs about " + formatBytes(bytes) + ", more than the limit of " +
                      formatBytes(double(limit)) + " (" + source +
                      (source == "--max-memory" ? ")" : "; raise it with --max-memory if swap will do)"));
}

std::uint64_t parseByteSize(const std::string& text, const std::string& option) {
  std::istringstream in(text);
  double value = 0.0;
  std::string unit;
  in >> value;
  const bool number = bool(in);
  in >> unit;
  for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
  double scale = -1.0;
  if (unit.empty() || unit == "B") scale = 1.0;
  else if (unit == "K" || unit == "KB" || unit == "KIB") scale = 1024.0;
  else if (unit == "M" || unit == "MB" || unit == "MIB") scale = 1024.0 * 1024.0;
  else if (unit == "G" || unit == "GB" || unit == "GIB") scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T" || unit == "TB" || unit == "TIB") scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  std::string rest;
  if (!number || scale < 0.0 || (in >> rest) || !(value > 0.0) || !std::isfinite(value * scale) ||
      value * scale >= 1.8e19)
    throw SceneError(option + " '" + text + "': expected a positive size such as 512M or 8G");
  return std::uint64_t(value * scale);
}

}  // namespace mfrt::core
