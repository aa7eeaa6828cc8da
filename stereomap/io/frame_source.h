#pragma once
// Where stereo frames come from: a stereomap data set (dataset_source.h), the KITTI odometry
// layout (kitti.h), a single pair or a video/camera (video_source.h), a raw camera's pairs
// rectified on the way (rectifying_source.h). `stereomap run` reads every input through this
// interface; pipeline/inputs.h chooses which.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"

namespace stereomap::io {

/// One stereo pair with its odometry.
struct StereoFrame {
  long index = 0;         ///< 0-based position in the input
  double time_s = 0.0;    ///< seconds since the first frame (or the input's own clock)
  cv::Mat left;           ///< 8-bit gray
  cv::Mat right;          ///< 8-bit gray, same size as left
  std::optional<Pose2D> odometry;  ///< robot pose from odometry; none for a static camera
  std::optional<Pose2D> truth;     ///< true robot pose, when the input knows it (simulator)
  std::vector<double> sonar_mm;    ///< sonar ring ranges (0 = no echo); empty without sonar
  /// True disparity (CV_32F, px, 0 = unknown) from a simulated data set's gt/disparity; read
  /// only for `--matcher ground-truth`, else empty.
  cv::Mat gt_disparity;
  std::string name;       ///< what to call the frame in messages, e.g. "left/000012.png"
};

/// A stream of frames. `next()` returns the next frame, std::nullopt at the end, or an error
/// for a frame that cannot be read (the caller decides whether to skip it or stop; a later call
/// goes on with the frame after it).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual Expected<std::optional<StereoFrame>> next() = 0;
  /// Number of frames when known, else -1.
  [[nodiscard]] virtual long size() const = 0;
  /// Frame rate of the input when known (for --realtime pacing), else 0.
  [[nodiscard]] virtual double rate_hz() const { return 0.0; }
};

/// `first`, then the frames of `rest`: a stream whose first frame was read to learn the image
/// size gets it back, since a camera cannot be opened twice (and a video need not be). size()
/// and rate_hz() are rest's.
std::unique_ptr<FrameSource> prepend_frame(StereoFrame first, std::unique_ptr<FrameSource> rest);

}  // namespace stereomap::io
