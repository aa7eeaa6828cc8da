#pragma once
// Runs the built `stereomap` binary (STEREOMAP_CLI) for the end-to-end tests: exit code and
// stderr, stdout discarded; and the simulated data set a suite of them shares.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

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

// A suite's simulated corridor (`simulate --scene corridor --seed 7`), made once per process in
// a temporary folder of the suite's own, and `run`'s output on it, made by the first test that
// asks (ctest runs each test in a process of its own: the others do not pay for it). Suite names
// the folder (Suite::kFolder) and the frames (Suite::kFrames): CRTP, so that every suite has its
// own statics.
template <typename Suite>
class SimulatedCorridorSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = std::filesystem::temp_directory_path() /
            (std::string(Suite::kFolder) + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(root_);
    data_ = root_ / "data";
    const Result r = run_cli("simulate --scene corridor --frames " +
                             std::to_string(Suite::kFrames) + " --seed 7 -o " + data_.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(root_); }

  // `run DATA -q` with the default settings, in ROOT/folder.
  static std::filesystem::path folder() {
    const std::filesystem::path out = root_ / "folder";
    if (!std::filesystem::exists(out / "summary.json")) {
      const Result r = run_cli("run " + data_.string() + " -q -o " + out.string());
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    return out;
  }

  static inline std::filesystem::path root_, data_;
};

}  // namespace stereomap
