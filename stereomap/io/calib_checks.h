#pragma once
// Checks shared by the calibration readers (calib.yaml, ROS camera_info, OpenCV FileStorage):
// each names the field it was given, so every reader reports its own key names.

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "stereomap/core/status.h"

namespace stereomap::io::detail {

[[nodiscard]] bool finite_positive(double v);

/// `text` (the contents of `path`) parsed as YAML; a syntax error names the file and line.
[[nodiscard]] Expected<YAML::Node> parse_yaml(const std::filesystem::path& path,
                                              const std::string& text);

/// A rows×cols matrix of finite doubles.
[[nodiscard]] Status check_mat(const cv::Mat& m, int rows, int cols, const char* name);

/// K = [fx 0 cx; 0 fy cy; 0 0 1] with positive focal lengths (K already checked as 3×3).
[[nodiscard]] Status check_camera_matrix(const cv::Mat& k, const char* name);

/// One row of 4, 5, 8, 12 or 14 finite coefficients; empty means no distortion.
[[nodiscard]] Status check_distortion(const cv::Mat& d, const char* name);

/// Orthonormal with determinant +1 (r already checked as 3×3).
[[nodiscard]] Status check_rotation(const cv::Mat& r, const char* name);

}  // namespace stereomap::io::detail
