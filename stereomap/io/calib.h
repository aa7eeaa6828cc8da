#pragma once
// calib.yaml: the stereo camera's calibration, shared by data sets (the simulator writes it),
// `stereomap calibrate` (writes it) and `run`/`disparity`/`rectify` (read it, or a ROS
// camera_info pair, or an OpenCV stereo file). Formats in docs/formats.md#calibyaml and
// docs/formats.md#calibration-formats.

#include <filesystem>
#include <optional>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"

namespace stereomap::io {

/// The calibration of a stereo pair. When `rectified` is true the images are already rectified
/// and only `rectified_intrinsics` and `baseline_mm` matter; otherwise the raw camera models and
/// the rectification (R1, R2, P1, P2, Q, as cv::stereoRectify returns them) are present.
struct Calibration {
  int image_width = 0;   ///< pixels
  int image_height = 0;  ///< pixels
  bool rectified = false;
  Intrinsics rectified_intrinsics;  ///< of the rectified pair (from P1 when not rectified)
  double baseline_mm = 0.0;         ///< > 0; from P2 when not rectified

  // Raw camera models (empty when `rectified`): 3×3 K, 1×N distortion, R 3×3, T 3×1 in mm.
  cv::Mat K1, D1, K2, D2, R, T;
  // Rectification: R1, R2 3×3, P1, P2 3×4, Q 4×4.
  cv::Mat R1, R2, P1, P2, Q;
  double rms_px = -1.0;  ///< stereo calibration RMS reprojection error, -1 when unknown

  std::optional<Mount> mount;  ///< where the head sits on the robot, when known

  /// The rectified rig that the distance model and projection use.
  [[nodiscard]] StereoRig rig() const {
    Intrinsics in = rectified_intrinsics;
    in.width = image_width;
    in.height = image_height;
    return {in, baseline_mm};
  }
};

/// Checks fields and their consistency; messages name the field.
Status validate(const Calibration& calib);

/// Reads and validates a calibration in any format stereomap accepts, told apart by content:
/// calib.yaml, a ROS camera_info pair (`path` is the left camera's file; camera_info.h) or an
/// OpenCV stereo FileStorage file (opencv_calib.h). Errors name the file and the field; a file
/// in none of the formats names the formats tried (docs/formats.md#calibration-formats).
Expected<Calibration> read_calibration(const std::filesystem::path& path);

/// Writes calib.yaml atomically.
Status write_calibration(const std::filesystem::path& path, const Calibration& calib);

/// Fills rectified_intrinsics and baseline_mm from P1 and P2.
Status derive_rectified_geometry(Calibration& calib);

}  // namespace stereomap::io
