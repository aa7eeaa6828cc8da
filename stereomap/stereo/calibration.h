#pragma once
// Stereo calibration from chessboard views (thesis §2.3.1: a calibration object of known
// geometry seen in several poses; five to ten views suffice). Two steps, so that a caller can
// stream images from disk and show progress between them:
//   1. detect_view(): chessboard corners with sub-pixel refinement in both images of one view;
//   2. calibrate_stereo(): per-camera then joint stereo calibration (cv::calibrateCamera,
//      cv::stereoCalibrate), rectification (cv::stereoRectify) and a quality report.
// The result is an Calibration ready for write_calibration() and for stereo::Rectifier.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::stereo {

/// The printed chessboard: counts of INNER corners (where four squares meet), not of squares.
struct ChessboardOptions {
  int inner_columns = 9;   ///< inner corners along a row; range [2, 64]
  int inner_rows = 6;      ///< inner corners along a column; range [2, 64]
  double square_mm = 0.0;  ///< side of one square in mm; must be set, range (0, 10000]
};

/// Checks counts and square size; messages name the field (`board.square_mm = 0: ...`).
[[nodiscard]] Status validate(const ChessboardOptions& board);

/// Parses "COLSxROWS" (inner corners, e.g. "9x6") into the counts of `board`, which keeps its
/// square size; the error quotes the text and the expected form.
[[nodiscard]] Status parse_board_size(std::string_view text, ChessboardOptions& board);

/// The lens distortion model fitted to each camera (OpenCV's coefficient order).
enum class DistortionModel {
  kRadial2,    ///< k1, k2: few parameters, for few views or mild lenses
  kBrown4,     ///< k1, k2, p1, p2 (k3 = 0): most webcams; the default
  kBrown5,     ///< k1, k2, p1, p2, k3: OpenCV's default model; k3 is often poorly determined
  kRational8,  ///< k1..k6, p1, p2: wide-angle lenses, needs many well-spread views
};

/// "radial2", "brown4", "brown5", "rational8".
[[nodiscard]] std::string_view to_string(DistortionModel model);
/// Inverse of to_string; the error lists the accepted names.
[[nodiscard]] Expected<DistortionModel> parse_distortion_model(std::string_view text);

struct StereoCalibrationOptions {
  ChessboardOptions board;
  DistortionModel distortion = DistortionModel::kBrown4;
  /// Half-size of cv::cornerSubPix's search window in pixels; range [2, 30]. It must stay
  /// below half a square's size in the image, or the refinement drifts to a neighbour corner.
  int corner_window_px = 5;
  /// Views with the board found in both images needed to calibrate; range [5, 10000]
  /// (the thesis: five to ten views suffice, §2.3.1).
  int min_views = 5;
  /// cv::stereoRectify's free scaling, range [0, 1]: 0 zooms so that every rectified pixel is
  /// valid (no black borders), 1 keeps every source pixel (black borders).
  double alpha = 0.0;
};

/// Checks every field; messages name the field, the value and the rule.
[[nodiscard]] Status validate(const StereoCalibrationOptions& options);

/// Why a view can or cannot be used.
enum class ViewStatus {
  kUsable,
  kLeftNotFound,   ///< the board was not found in the left image
  kRightNotFound,  ///< ... in the right image
  kBothNotFound,   ///< ... in neither image
};
/// "usable", "board not found in the left image", ...
[[nodiscard]] std::string_view to_string(ViewStatus status);

/// The chessboard corners of one stereo view, row by row from the board's first inner corner.
struct ViewCorners {
  std::string name;  ///< how reports name the view (e.g. the left image's file name)
  cv::Size left_size, right_size;                 ///< image sizes in pixels
  std::vector<cv::Point2f> left, right;           ///< empty unless `status` is kUsable
  ViewStatus status = ViewStatus::kBothNotFound;
  [[nodiscard]] bool usable() const { return status == ViewStatus::kUsable; }
};

/// Finds the board in both 8-bit images of one view (gray or BGR) and refines the corners to
/// sub-pixel accuracy. The right image's corner order is reversed when the detector started
/// from the opposite end of the board there, so that left[i] and right[i] are the same corner.
/// A board not found is a status of the result, not an error; errors are bad images or options.
[[nodiscard]] Expected<ViewCorners> detect_view(std::string name, const cv::Mat& left,
                                                const cv::Mat& right,
                                                const StereoCalibrationOptions& options);

/// The reprojection errors of one used view, in pixels.
struct ViewError {
  std::string name;
  double left_rms_px = 0.0;
  double right_rms_px = 0.0;
  /// Largest vertical offset between matching corners after rectification.
  double epipolar_max_px = 0.0;
};

/// How good a calibration is; the CLI prints it, the file keeps only `rms_px`.
struct CalibrationReport {
  double rms_px = 0.0;  ///< stereo RMS reprojection error over both cameras and all views
  double left_rms_px = 0.0;   ///< the left camera's own calibration RMS (cv::calibrateCamera)
  double right_rms_px = 0.0;  ///< the right camera's
  double baseline_mm = 0.0;   ///< distance between the optical centres, |T|
  /// Vertical offset |y_left - y_right| of matching corners after rectification, over all
  /// corners of all used views: 0 for a perfect rectification.
  double epipolar_mean_px = 0.0;
  double epipolar_max_px = 0.0;
  std::vector<ViewError> views;  ///< the used views, in input order
  std::vector<std::pair<std::string, ViewStatus>> rejected;  ///< the views left out, and why
};

struct StereoCalibrationResult {
  Calibration calibration;  ///< raw models, R, T, R1, R2, P1, P2, Q, rms_px, rig geometry
  CalibrationReport report;
};

/// Calibrates the rig from the views (usable and not; the unusable ones are only reported).
/// Errors: fewer than `min_views` usable views (the message lists the rejected ones), images of
/// different sizes (naming the view), a view whose corner count does not match the board, a
/// failed solve, and a rig that cannot be rectified side by side (cameras swapped or stacked
/// vertically).
[[nodiscard]] Expected<StereoCalibrationResult> calibrate_stereo(
    std::span<const ViewCorners> views, const StereoCalibrationOptions& options);

/// The board's inner corners in its own plane (z = 0), in mm, in detector order.
[[nodiscard]] std::vector<cv::Point3f> board_points(const ChessboardOptions& board);

}  // namespace stereomap::stereo
