// See output_file.h.
#include "core/output_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "core/errors.h"

namespace mfrt::core {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxLinks = 40;  // as the kernel's ELOOP limit

// Registered temporary files, readable from a signal handler: a slot's path is written
// while its state is kWriting and only read while kReady.
constexpr int kSlots = 32;
constexpr std::size_t kPathMax = 4096;
enum : int { kFree = 0, kWriting = 1, kReady = 2 };
std::array<std::atomic<int>, kSlots> g_state{};
char g_paths[kSlots][kPathMax];

int registerTemp(const std::string& path) {
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (g_state[i].compare_exchange_strong(expected, kWriting)) {
      std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
      g_state[i].store(kReady);
      return i;
    }
  }
  return -1;  // more than kSlots at once: still removed on error, just not on a signal
}

void unregisterTemp(int slot) {
  if (slot >= 0) g_state[slot].store(kFree);
}

extern "C" void removeTempsAndReraise(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (g_state[i].load() == kReady) ::unlink(g_paths[i]);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

std::string parentOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string errnoText(int e) { return std::error_code(e, std::generic_category()).message(); }

}  // namespace

std::string describeNonRegularFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ELOOP) return "a symlink loop";
    if (errno == ENOENT) {
      struct stat lst {};
      if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode)) return "a dangling symlink";
      return "";
    }
    if (errno == ENOTDIR) return "";
    return "not accessible (" + errnoText(errno) + ")";
  }
  if (S_ISREG(st.st_mode)) return "";
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

void requireRegularFile(const std::string& path, const std::string& what) {
  const std::string kind = describeNonRegularFile(path);
  if (!kind.empty()) throw IoError(path + ": " + what + " is " + kind + " (expected a regular file)");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw IoError(path + ": " + what + " not found");
}

OutputTarget resolveOutputTarget(const std::string& path) {
  OutputTarget t;
  t.requested = path;
  fs::path p(path);
  for (int links = 0;; ++links) {
    struct stat lst {};
    if (::lstat(p.c_str(), &lst) != 0 || !S_ISLNK(lst.st_mode)) break;
    if (links == kMaxLinks) throw IoError(path + ": output is a symlink loop");
    std::error_code ec;
    const fs::path next = fs::read_symlink(p, ec);
    if (ec) throw IoError(path + ": cannot read the symlink " + p.string() + ": " + ec.message());
    p = next.is_absolute() ? next : fs::path(parentOf(p.string())) / next;
  }
  t.target = p.string();
  struct stat st {};
  if (::stat(t.target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw IoError(path + ": output path is a folder");
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      t.inPlace = true;
      if (::access(t.target.c_str(), W_OK) != 0)
        throw IoError(path + ": output is " + describeNonRegularFile(t.target) + " that is not writable");
      return t;
    }
    if (!S_ISREG(st.st_mode))
      throw IoError(path + ": output is " + describeNonRegularFile(t.target) +
                    "; expected a regular file, a character device or a FIFO");
  }
  const std::string parent = parentOf(t.target);
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    throw IoError(path + ": output folder '" + parent + "' does not exist");
  if (::access(parent.c_str(), W_OK) != 0)
    throw IoError(path + ": output folder '" + parent + "' is not writable");
  return t;
}

void checkOutputIsNotAnInput(const std::string& output, const std::vector<std::string>& inputs) {
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec) && !ec)
      throw IoError(output + ": the output is the input " + in + "; writing it would destroy the input");
  }
}

std::string temporaryPathFor(const std::string& target) {
  const fs::path t(target);
  return (fs::path(parentOf(target)) / ("." + t.filename().string() + ".tmp" +
                                        std::to_string(::getpid()))).string();
}

int removeStaleTempFiles(const std::string& target) {
  const std::string prefix = "." + fs::path(target).filename().string() + ".tmp";
  const std::string folder = parentOf(target);
  DIR* dir = ::opendir(folder.c_str());
  if (!dir) return 0;
  int removed = 0;
  while (const dirent* e = ::readdir(dir)) {
    const std::string name = e->d_name;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid <= 0 || pid == ::getpid()) continue;
    // Only a dead process's file (ESRCH) that this user owns, and only a regular file.
    if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
    const std::string full = folder + "/" + name;
    struct stat st {};
    if (::lstat(full.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid()) continue;
    if (::unlink(full.c_str()) == 0) ++removed;
  }
  ::closedir(dir);
  return removed;
}

TemporaryOutput::TemporaryOutput(const OutputTarget& target) : m_target(target) {
  if (m_target.inPlace) {
    m_path = m_target.target;
    return;
  }
  removeStaleTempFiles(m_target.target);
  m_path = temporaryPathFor(m_target.target);
  m_slot = registerTemp(m_path);
}

TemporaryOutput::~TemporaryOutput() {
  if (!m_target.inPlace && !m_done) ::unlink(m_path.c_str());
  unregisterTemp(m_slot);
}

void TemporaryOutput::commit() {
  if (m_target.inPlace) {
    m_done = true;
    return;
  }
  std::error_code ec;
  fs::rename(m_path, m_target.target, ec);
  if (ec) throw IoError(m_target.requested + ": cannot move the finished file into place: " + ec.message());
  m_done = true;
  unregisterTemp(m_slot);
  m_slot = -1;
}

void writeFileSafely(const std::string& path, const std::string& bytes, const std::string& what) {
  const OutputTarget target = resolveOutputTarget(path);
  TemporaryOutput tmp(target);
  const int flags = O_WRONLY | O_CLOEXEC | (target.inPlace ? 0 : O_CREAT | O_TRUNC);
  const int fd = ::open(tmp.path().c_str(), flags, 0666);
  if (fd < 0) throw IoError(path + ": cannot open for writing " + what + ": " + errnoText(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      ::close(fd);
      throw IoError(path + ": cannot write " + what + ": " + errnoText(e));
    }
    done += std::size_t(n);
  }
  if (!target.inPlace && ::fsync(fd) != 0 && errno != EINVAL) {
    const int e = errno;
    ::close(fd);
    throw IoError(path + ": cannot write " + what + ": " + errnoText(e));
  }
  if (::close(fd) != 0) throw IoError(path + ": cannot write " + what + ": " + errnoText(errno));
  tmp.commit();
}

void installTempFileCleanup() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    ::sigaction(sig, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // e.g. nohup: keep ignoring
    struct sigaction sa {};
    sa.sa_handler = removeTempsAndReraise;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    ::sigaction(sig, &sa, nullptr);
  }
}

}  // namespace mfrt::core
