// Safe output paths for every file mfrt writes (images, .vdb conversions, --stats JSON).
// A regular file (or a missing one) is replaced atomically: the data goes to a temporary
// `.NAME.tmpPID` beside it, renamed over it when complete. A symlink is followed (up to 40
// links) and its final target replaced that way, so the link stays a link. Character devices
// and FIFOs (/dev/null, /dev/full, a pipe) are written in place: a rename would replace the
// device node itself. Block devices, sockets and folders are refused.
//
// Temporary files are registered while they exist; installTempFileCleanup() (called by the
// tools' main()) removes the registered ones on SIGINT/SIGTERM/SIGHUP before the signal ends
// the process. removeStaleTempFiles() removes `.NAME.tmpPID` files a killed earlier run left
// beside NAME: only those owned by this user whose PID is no running process.
#pragma once

#include <string>
#include <vector>

namespace mfrt::core {

/// Where the bytes for `path` end up and how they get there.
struct OutputTarget {
  std::string requested;  ///< the path as given (for messages)
  std::string target;     ///< after following symlinks
  bool inPlace = false;   ///< character device or FIFO: written directly, no temporary file
};

/// Resolves `path` for writing; throws IoError for a folder, a block device, a socket, a
/// symlink loop or a missing/unwritable folder.
OutputTarget resolveOutputTarget(const std::string& path);

/// Throws IoError when `output` names the same file as one of `inputs` (after links).
void checkOutputIsNotAnInput(const std::string& output, const std::vector<std::string>& inputs);

/// The temporary file for a target: `.NAME.tmpPID` in the target's folder.
std::string temporaryPathFor(const std::string& target);

/// Removes stale `.NAME.tmpPID` files beside `target` (see above); returns how many.
int removeStaleTempFiles(const std::string& target);

/// A registered temporary file: removed on destruction unless commit() renamed it into
/// place, and removed by the signal handler if the process is interrupted meanwhile.
class TemporaryOutput {
 public:
  explicit TemporaryOutput(const OutputTarget& target);
  ~TemporaryOutput();
  TemporaryOutput(const TemporaryOutput&) = delete;
  TemporaryOutput& operator=(const TemporaryOutput&) = delete;

  /// The path to write to: the temporary file, or the target itself when in place.
  const std::string& path() const { return m_path; }
  /// Renames the temporary file over the target (no-op in place); throws IoError.
  void commit();

 private:
  OutputTarget m_target;
  std::string m_path;
  int m_slot = -1;
  bool m_done = false;
};

/// Writes `bytes` to `path` through TemporaryOutput; every write and the close are checked
/// (IoError with the system's reason, e.g. "No space left on device").
void writeFileSafely(const std::string& path, const std::string& bytes, const std::string& what);

/// Installs SIGINT/SIGTERM/SIGHUP handlers that remove registered temporary files and then
/// end the process by the same signal. For main() only; idempotent.
void installTempFileCleanup();

/// A description of what a non-regular, existing path is ("a directory", "a FIFO",
/// "a character device", "a symlink loop", ...), or "" for a regular file or a missing one.
std::string describeNonRegularFile(const std::string& path);

/// Throws IoError "<path>: <what> not found" for a missing file, or "<path>: <what> is a
/// directory (expected a regular file)" and the like for anything else but a regular file.
void requireRegularFile(const std::string& path, const std::string& what);

}  // namespace mfrt::core
