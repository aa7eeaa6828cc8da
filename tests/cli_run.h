#pragma once
// Runs the built `stereomap` binary (STEREOMAP_CLI) for the end-to-end tests: exit code and
// stderr, stdout discarded.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "stereomap/core/files.h"

namespace stereomap {

struct Result {
  int exit_code = -1;
  std::string err;
};

// Runs the binary with `args`, stdout discarded, stderr captured; with `timeout_s` > 0 it is
// killed after that many seconds (exit code 124 or 137).
inline Result run_cli(const std::string& args, int timeout_s = 0) {
  const std::filesystem::path err =
      std::filesystem::temp_directory_path() / ("stereomap_e2e_err_" + std::to_string(::getpid()));
  const std::string limit =
      timeout_s > 0 ? "timeout -k 5 " + std::to_string(timeout_s) + " " : std::string();
  const std::string cmd =
      limit + std::string(STEREOMAP_CLI) + " " + args + " >/dev/null 2>" + err.string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_file(err).value();
  std::filesystem::remove(err);
  return r;
}

}  // namespace stereomap
