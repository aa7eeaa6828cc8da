#pragma once
// The calibration of a stereo camera (calib.yaml and the other formats io reads are ways of
// writing it down: docs/formats.md#calibration-formats) and the checks every reader and the
// rectifier apply to it, each naming the field it was given so that every reader reports its
// own key names.

#include <optional>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"

namespace stereomap::stereo {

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

/// Fills rectified_intrinsics and baseline_mm from P1 and P2.
Status derive_rectified_geometry(Calibration& calib);

namespace detail {

[[nodiscard]] bool finite_positive(double v);

/// A rows×cols matrix of finite doubles.
[[nodiscard]] Status check_mat(const cv::Mat& m, int rows, int cols, const char* name);

/// K = [fx 0 cx; 0 fy cy; 0 0 1] with positive focal lengths (K already checked as 3×3).
[[nodiscard]] Status check_camera_matrix(const cv::Mat& k, const char* name);

/// One row of 4, 5, 8, 12 or 14 finite coefficients; empty means no distortion.
[[nodiscard]] Status check_distortion(const cv::Mat& d, const char* name);

/// Orthonormal with determinant +1 (r already checked as 3×3).
[[nodiscard]] Status check_rotation(const cv::Mat& r, const char* name);

}  // namespace detail

}  // namespace stereomap::stereo
