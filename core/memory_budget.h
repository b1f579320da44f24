// Memory checks before big allocations (issue 19): a frame of 16384^2, shadow fields of
// 1024^3 per light or a dense conversion of 1024^3 voxels need gigabytes; without a check they
// end in std::bad_alloc ("internal error") or the OOM killer. Each big allocation's estimate
// goes through requireMemory() first, which refuses with the estimate and the limit.
//
// The limit is the process-wide value set by setMemoryLimit() (`--max-memory`), else the
// memory available now: MemAvailable of /proc/meminfo, lowered to RLIMIT_AS and to a cgroup
// v2 memory.max when those are set. An estimate is of one phase's peak (all its buffers at
// once), not of the whole process.
#pragma once

#include <cstdint>
#include <string>

namespace mfrt::core {

/// Sets the limit in bytes (0 = the available memory, the default).
void setMemoryLimit(std::uint64_t bytes);
/// The limit requireMemory() checks against now, and where it comes from ("--max-memory",
/// "available memory").
std::uint64_t memoryLimit(std::string* source = nullptr);

/// Throws UnsupportedError "<what> needs about X GiB, more than the limit of Y GiB (<source>)"
/// when `bytes` exceeds memoryLimit().
void requireMemory(double bytes, const std::string& what);

/// Parses "512M", "8G", "1.5GiB", "1000000" (bytes), K/M/G/T as powers of 1024; throws
/// SceneError naming `option` otherwise.
std::uint64_t parseByteSize(const std::string& text, const std::string& option);

/// "12.0 GiB", "512 MiB", "4 KiB", "100 B".
std::string formatBytes(double bytes);

}  // namespace mfrt::core
