#pragma once
// `.sd` sonar data: per frame one line `frame x_mm y_mm theta_deg r0 r1 ... r15` (the robot's
// odometry pose and the ring's ranges in mm, 0 = no echo), under a header that names the
// version, the number of sonars and their poses on the robot. Same rules as `.cd`: appended and
// flushed frame by frame; the reader drops and reports a truncated last line.
// Format: docs/formats.md#sd-sonar-data.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/mapping/sonar.h"

namespace stereomap::io {

/// One frame of sonar readings.
struct SdFrame {
  long frame = 0;                 ///< frame index, as in the data set
  Pose2D robot;                   ///< odometry pose (mm, radians)
  std::vector<double> ranges_mm;  ///< one per sensor; 0 = no echo
};

/// A whole .sd file as read.
struct SdFile {
  int version = 1;
  std::vector<mapping::SonarSensor> sensors;  ///< from the header
  std::vector<SdFrame> frames;
  bool truncated = false;
  std::string truncation;  ///< `sonar.sd:77: last line is incomplete (dropped)` when truncated
};

/// The text of one frame's line, exactly as the writer appends it: x, y with 1 decimal, theta
/// in degrees [0, 360) with 2, ranges as whole mm (not finite or <= 0 written as 0).
std::string format_sd_frame(const SdFrame& frame);

/// Appends frames to a .sd file, one write and flush per frame.
class SonarDataWriter {
 public:
  /// Creates (truncates) `path` and writes the two header lines for `sensors`.
  [[nodiscard]] static Expected<SonarDataWriter> create(
      const std::filesystem::path& path, const std::vector<mapping::SonarSensor>& sensors);
  /// Appends one frame; its range count must match the sensors'.
  Status write(const SdFrame& frame);
  /// Flushes and closes; the destructor does the same, silently.
  Status close();
  /// Frames written so far.
  [[nodiscard]] std::size_t frames() const { return frames_; }

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::filesystem::path path_;
  std::unique_ptr<std::FILE, Closer> file_;
  std::size_t sensors_ = 0;
  std::size_t frames_ = 0;
  bool failed_ = false;
};

/// Reads a .sd file; errors name the file and line.
[[nodiscard]] Expected<SdFile> read_sonar_data(const std::filesystem::path& path);

}  // namespace stereomap::io
