#pragma once
// What the calibration readers (calib.yaml, ROS camera_info, OpenCV FileStorage) share: YAML
// parsing, and the calibration's matrix checks from the stereo module.

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io::detail {

/// `text` (the contents of `path`) parsed as YAML; a syntax error names the file and line.
[[nodiscard]] Expected<YAML::Node> parse_yaml(const std::filesystem::path& path,
                                              const std::string& text);

// The matrix checks are the calibration's own (stereo/camera_calibration.h).
using stereo::detail::check_camera_matrix;
using stereo::detail::check_distortion;
using stereo::detail::check_mat;
using stereo::detail::check_rotation;
using stereo::detail::finite_positive;

}  // namespace stereomap::io::detail
