#pragma once
// Rectification of raw stereo pairs (thesis §2.3.2): undistort both images and rotate them onto
// a common image plane so that matching points share a row. The per-pixel lookup tables come
// from cv::initUndistortRectifyMap once, when the Rectifier is made; each frame is then two
// cv::remap calls into buffers the caller keeps between frames.

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::stereo {

/// A rectified pair. Keep one between frames: cv::remap reuses its buffers when the size and
/// type stay the same, so steady-state rectification allocates nothing.
struct RectifiedPair {
  cv::Mat left;
  cv::Mat right;
};

/// Which camera of the pair an image comes from.
enum class Side { kLeft, kRight };

/// Rectifies raw pairs with the maps of one calibration. Made once (the maps cost about as
/// much as several frames), used for every frame; rectify() is const and safe to call from
/// several threads with separate outputs.
class Rectifier {
 public:
  /// Validates `calib` (validate(): fields present and consistent) and, for a raw camera,
  /// computes the maps. A `rectified: true` calibration makes a pass-through rectifier.
  [[nodiscard]] static Expected<Rectifier> create(const Calibration& calib);

  /// Rectifies one pair (8- or 16-bit, 1 to 4 channels; the output has the input's type).
  /// Fails, naming the image and both sizes, when an image's size differs from the
  /// calibration's. A pass-through rectifier makes `out` share the inputs' pixels (no copy).
  /// Pixels that map outside the raw image are 0.
  [[nodiscard]] Status rectify(const cv::Mat& left, const cv::Mat& right,
                               RectifiedPair& out) const;

  /// The check rectify() makes of each input: the calibration's size, 8- or 16-bit, 1 to 4
  /// channels. The message names the side and both sizes; a caller with file names can call it
  /// per file first to put the file into the message.
  [[nodiscard]] Status check_input(const cv::Mat& image, Side side) const;

  /// True when the calibration said the images are already rectified.
  [[nodiscard]] bool passes_through() const { return passes_through_; }
  /// The raw (and rectified) image size in pixels that rectify() accepts.
  [[nodiscard]] cv::Size image_size() const { return size_; }
  /// The rectified rig (f, cx, cy from P1, baseline from P2) for the distance model and the
  /// projection: the numbers that describe rectify()'s output.
  [[nodiscard]] const StereoRig& rig() const { return rig_; }

 private:
  Rectifier() = default;

  bool passes_through_ = false;
  cv::Size size_;
  StereoRig rig_;
  // Fixed-point maps (CV_16SC2 integer part + CV_16UC1 1/32-pixel fraction): half the memory
  // of float maps and faster in cv::remap, at 1/32 px resolution.
  cv::Mat left_map1_, left_map2_, right_map1_, right_map2_;
};

}  // namespace stereomap::stereo
