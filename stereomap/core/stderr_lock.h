#pragma once
// One lock for everything that writes to the process's stderr (fd 2), shared with the image
// decoders, which point fd 2 at a capture file while libpng or libjpeg may print there
// (stereomap/io/images.cpp). Without it a line written by one thread while another decodes (run
// reads frames ahead on a thread of its own) lands in the capture and is lost.

#include <cstdio>
#include <mutex>
#include <string_view>

namespace stereomap {

/// The lock; hold it around any write to stderr, and never while decoding under it.
inline std::mutex& stderr_mutex() {
  static std::mutex m;
  return m;
}

/// Writes `line` and a line break to stderr under the lock, flushed.
inline void print_stderr_line(std::string_view line) {
  const std::lock_guard lock(stderr_mutex());
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace stereomap
