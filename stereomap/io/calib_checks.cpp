#include "stereomap/io/calib_checks.h"

#include <cmath>
#include <string>

namespace stereomap::io::detail {

Expected<YAML::Node> parse_yaml(const std::filesystem::path& path, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::error(path.string() + ": not valid YAML (line " +
                         std::to_string(e.mark.line + 1) + ")");
  }
}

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

}  // namespace stereomap::io::detail
