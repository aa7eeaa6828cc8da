#pragma once
// Shared by the libFuzzer harnesses: one scratch folder per process (made on first use, removed
// at exit), files in it overwritten by each input, and the checks every harness makes on what a
// parser returns.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "stereomap/core/status.h"

namespace stereomap::fuzz {

/// The process's scratch folder under $TMPDIR, else /dev/shm (memory: no disk writes for the
/// millions of inputs), else /tmp. libFuzzer runs inputs one after the other in one process, so
/// the files in it are reused, never piled up.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::error_code ec;
    const std::string base = tmp && *tmp                                ? tmp
                             : std::filesystem::is_directory("/dev/shm", ec) ? "/dev/shm"
                                                                             : "/tmp";
    std::string pattern = base + "/stereomap-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) {
      std::perror("stereomap fuzz: mkdtemp");
      std::abort();
    }
    std::filesystem::path made(pattern);
    static const std::filesystem::path to_remove = made;
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(to_remove, ignored);
    });
    return made;
  }();
  return dir;
}

/// Writes `bytes` to `relative` inside the scratch folder (replacing it) and returns its path.
inline std::filesystem::path write_scratch(const std::filesystem::path& relative,
                                           std::string_view bytes) {
  const std::filesystem::path path = scratch_dir() / relative;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "stereomap fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// The project's rule for bad input: the CLI prints a Status as one line on stderr, so a
/// message must be non-empty and hold no line break. A broken rule is a finding (abort).
inline void check_one_line(const Status& status) {
  if (status.is_ok()) return;
  const std::string& m = status.message();
  if (m.empty() || m.find_first_of("\r\n") != std::string::npos) {
    std::fprintf(stderr, "stereomap fuzz: error message is not one line: [%s]\n", m.c_str());
    std::abort();
  }
}

/// A property a parser promises was broken: report it and abort, so that libFuzzer saves the
/// input as a crash.
[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "stereomap fuzz: %s\n", what);
  std::abort();
}

}  // namespace stereomap::fuzz
