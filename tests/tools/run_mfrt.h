// Runs the real `mfrt` binary (MFRT_BINARY) for CLI tests: exit code and combined output.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mfrt::testing {

struct RunResult {
  int exitCode;
  std::string output;  ///< stdout + stderr
};

/// `mfrt ARGS` through the shell; output captured via a temporary file.
inline RunResult runMfrt(const std::string& args) {
  namespace fs = std::filesystem;
  static int counter = 0;
  const fs::path log = fs::temp_directory_path() /
                       ("mfrt-cli-" + std::to_string(::getpid()) + "-" + std::to_string(++counter) + ".log");
  const std::string cmd = std::string(MFRT_BINARY) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  fs::remove(log);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

}  // namespace mfrt::testing
