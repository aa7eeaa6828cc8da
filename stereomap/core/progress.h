#pragma once
// A one-line progress display for long work: frames done, rate, ETA. It draws only when the
// stream is a terminal and stays silent otherwise (logs, CI, pipes).

#include <chrono>
#include <cstdio>
#include <string>

namespace stereomap {

class Progress {
 public:
  /// `total` may be 0 when unknown (no ETA then). `stream` is usually stderr.
  Progress(std::string label, long total, std::FILE* stream = stderr);
  /// Same, with the terminal check replaced by `enabled` (tests).
  Progress(std::string label, long total, std::FILE* stream, bool enabled);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Reports `done` items finished, with an optional short note ("12 objects").
  void update(long done, const std::string& note = {});
  /// Clears the line.
  void finish();
  [[nodiscard]] bool enabled() const { return enabled_; }

  /// The shortest time over which a rate (and so an ETA) is shown.
  static constexpr double kMinRateSeconds = 0.5;

  /// The text of the line for `done` items after `elapsed_s` seconds (exposed for tests).
  static std::string format(const std::string& label, long done, long total, double elapsed_s,
                            const std::string& note);

 private:
  std::string label_;
  long total_;
  std::FILE* stream_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace stereomap
