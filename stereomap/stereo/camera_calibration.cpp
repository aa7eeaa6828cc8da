#include "stereomap/stereo/camera_calibration.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace stereomap::stereo {

namespace detail {

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }

Status check_mat(const cv::Mat& m, int rows, int cols, const char* name) {
  if (m.empty()) return Status::error(std::string(name) + ": missing");
  if (m.type() != CV_64FC1) return Status::error(std::string(name) + ": must hold doubles");
  if (m.rows != rows || m.cols != cols) {
    return Status::error(std::string(name) + ": must be " + std::to_string(rows) + "x" +
                         std::to_string(cols) + ", is " + std::to_string(m.rows) + "x" +
                         std::to_string(m.cols));
  }
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c)
      if (!std::isfinite(m.at<double>(r, c))) {
        return Status::error(std::string(name) + ": contains a non-finite value");
      }
  return Status::ok();
}

// The last row must be exactly 0 0 1: a file that normalised K differently is caught here.
Status check_camera_matrix(const cv::Mat& k, const char* name) {
  const bool ok = k.at<double>(0, 0) > 0 && k.at<double>(1, 1) > 0 && k.at<double>(1, 0) == 0 &&
                  k.at<double>(2, 0) == 0 && k.at<double>(2, 1) == 0 && k.at<double>(2, 2) == 1;
  if (!ok) {
    return Status::error(std::string(name) +
                         ": not a camera matrix (fx, fy must be > 0, the last row 0 0 1)");
  }
  return Status::ok();
}

// OpenCV's distortion models have 4, 5, 8, 12 or 14 coefficients; none means no distortion.
Status check_distortion(const cv::Mat& d, const char* name) {
  if (d.empty()) return Status::ok();
  if (d.type() != CV_64FC1) return Status::error(std::string(name) + ": must hold doubles");
  const int n = d.cols;
  if (d.rows != 1 || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    return Status::error(std::string(name) + ": has " + std::to_string(d.total()) +
                         " coefficients, must be a list of 4, 5, 8, 12 or 14");
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(d.at<double>(0, i))) {
      return Status::error(std::string(name) + ": contains a non-finite value");
    }
  }
  return Status::ok();
}

// Orthonormal with determinant +1, to the 12 digits the file keeps (1e-6 leaves room for
// hand-copied values and catches a transposed or mistyped entry).
Status check_rotation(const cv::Mat& r, const char* name) {
  const cv::Mat err = r.t() * r - cv::Mat::eye(3, 3, CV_64F);
  if (cv::norm(err, cv::NORM_INF) > 1e-6 || cv::determinant(r) <= 0) {
    return Status::error(std::string(name) + ": not a rotation matrix");
  }
  return Status::ok();
}

}  // namespace detail

namespace {

using detail::check_camera_matrix;
using detail::check_distortion;
using detail::check_mat;
using detail::check_rotation;
using detail::finite_positive;

// What stereomap's matchers assume of a rectified pair: one camera matrix for both (rows
// aligned, equal cx so disparity is x_left - x_right), the right camera on the left one's +x.
Status check_rectified_projections(const cv::Mat& p1, const cv::Mat& p2) {
  const auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
  };
  const bool left_ok = p1.at<double>(0, 0) > 0 && p1.at<double>(1, 1) > 0 &&
                       p1.at<double>(0, 3) == 0 && p1.at<double>(1, 3) == 0 &&
                       p1.at<double>(2, 2) == 1 && p1.at<double>(2, 3) == 0;
  if (!left_ok) {
    return Status::error("P1: not a rectified left projection [fx 0 cx 0; 0 fy cy 0; 0 0 1 0]");
  }
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col)
      if (!near(p2.at<double>(r, col), p1.at<double>(r, col))) {
        return Status::error("P2: its camera matrix differs from P1's (P2[" + std::to_string(r) +
                             "][" + std::to_string(col) + "] = " +
                             std::to_string(p2.at<double>(r, col)) +
                             "); rectify with zero disparity at infinity and side by side");
      }
  if (p2.at<double>(1, 3) != 0 || p2.at<double>(2, 3) != 0) {
    return Status::error("P2: the cameras are not side by side (P2[1][3] and P2[2][3] must be 0)");
  }
  if (!(p2.at<double>(0, 3) < 0)) {
    return Status::error("P2[0][3] = " + std::to_string(p2.at<double>(0, 3)) +
                         ": must be < 0 (-f * baseline); are left and right swapped?");
  }
  return Status::ok();
}

}  // namespace

Status validate(const Calibration& c) {
  if (c.image_width <= 0 || c.image_height <= 0 || c.image_width > 20000 ||
      c.image_height > 20000) {
    return Status::error("image_width/image_height = " + std::to_string(c.image_width) + "x" +
                         std::to_string(c.image_height) + ": must be in [1, 20000]");
  }
  const Intrinsics& in = c.rectified_intrinsics;
  if (!finite_positive(in.fx) || !finite_positive(in.fy)) {
    return Status::error("fx/fy: must be positive focal lengths in pixels");
  }
  if (!std::isfinite(in.cx) || !std::isfinite(in.cy)) {
    return Status::error("cx/cy: must be finite");
  }
  if (!finite_positive(c.baseline_mm)) {
    return Status::error("baseline_mm = " + std::to_string(c.baseline_mm) + ": must be > 0");
  }
  if (!c.rectified) {
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.K1, 3, 3, "K1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.K2, 3, 3, "K2"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R, 3, 3, "R"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.T, 3, 1, "T"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R1, 3, 3, "R1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R2, 3, 3, "R2"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.P1, 3, 4, "P1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.P2, 3, 4, "P2"));
    if (!c.Q.empty()) STEREOMAP_RETURN_IF_ERROR(check_mat(c.Q, 4, 4, "Q"));
    STEREOMAP_RETURN_IF_ERROR(check_camera_matrix(c.K1, "K1"));
    STEREOMAP_RETURN_IF_ERROR(check_camera_matrix(c.K2, "K2"));
    STEREOMAP_RETURN_IF_ERROR(check_distortion(c.D1, "D1"));
    STEREOMAP_RETURN_IF_ERROR(check_distortion(c.D2, "D2"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R, "R"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R1, "R1"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R2, "R2"));
    STEREOMAP_RETURN_IF_ERROR(check_rectified_projections(c.P1, c.P2));
    // The rectified geometry must agree with P1/P2 (a hand-edited file is caught here).
    const double fx = c.P1.at<double>(0, 0);
    const double b = -c.P2.at<double>(0, 3) / c.P2.at<double>(0, 0);
    const auto differs = [](double a, double ref) {
      return std::abs(a - ref) > 1e-6 * std::max(1.0, std::abs(ref));
    };
    if (differs(in.fx, fx) || differs(in.fy, c.P1.at<double>(1, 1)) ||
        differs(in.cx, c.P1.at<double>(0, 2)) || differs(in.cy, c.P1.at<double>(1, 2))) {
      return Status::error("fx/fy/cx/cy: disagree with P1");
    }
    if (std::abs(b - c.baseline_mm) > 1e-3) {
      return Status::error("baseline_mm = " + std::to_string(c.baseline_mm) +
                           ": disagrees with P2 (" + std::to_string(b) + ")");
    }
  }
  if (c.mount) {
    const Mount& m = *c.mount;
    for (double v : {m.yaw_rad, m.offset_x_mm, m.offset_y_mm, m.height_mm, m.tilt_rad}) {
      if (!std::isfinite(v)) return Status::error("mount: values must be finite");
    }
    if (m.height_mm < 0) return Status::error("mount.height_mm: must be >= 0");
  }
  return Status::ok();
}

Status derive_rectified_geometry(Calibration& c) {
  STEREOMAP_RETURN_IF_ERROR(check_mat(c.P1, 3, 4, "P1"));
  STEREOMAP_RETURN_IF_ERROR(check_mat(c.P2, 3, 4, "P2"));
  c.rectified_intrinsics.fx = c.P1.at<double>(0, 0);
  c.rectified_intrinsics.fy = c.P1.at<double>(1, 1);
  c.rectified_intrinsics.cx = c.P1.at<double>(0, 2);
  c.rectified_intrinsics.cy = c.P1.at<double>(1, 2);
  c.rectified_intrinsics.width = c.image_width;
  c.rectified_intrinsics.height = c.image_height;
  // P2 = [f 0 cx' f*Tx]: Tx is the right camera's x offset in the rectified frame (negative).
  c.baseline_mm = std::abs(c.P2.at<double>(0, 3) / c.P2.at<double>(0, 0));
  return Status::ok();
}

}  // namespace stereomap::stereo
