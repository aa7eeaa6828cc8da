#pragma once
// A stereo calibration written by cv::FileStorage (YAML, XML or JSON) with the names of
// cv::stereoCalibrate/cv::stereoRectify's outputs, as OpenCV's stereo_calib sample and many
// scripts save them. read_calibration() reads one through here. Keys and units:
// docs/formats.md#opencv-stereo-calibration.

#include <filesystem>
#include <string>

#include <yaml-cpp/yaml.h>

#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io {

/// Reads `text`, the contents of `path`: M1, D1, M2, D2, R, T (required), R1, R2, P1, P2, Q
/// (all four of R1..P2 or none; when none, cv::stereoRectify computes them with zero disparity
/// at infinity and alpha 0), and the image size (image_width and image_height, or imageSize /
/// image_size as [width, height]). T is in mm unless `T_unit` says cm or m. Errors name `path`
/// and the key.
/// This overload takes the file as OpenCV writes it in XML (`text`); OpenCV's parser reads it.
Expected<stereo::Calibration> read_opencv_calibration(const std::filesystem::path& path,
                                                      const std::string& text);

/// The same for a YAML or JSON file already parsed by yaml-cpp (`root`): only the keys above are
/// taken, checked for their shape and passed on as cv::FileStorage's own output, so OpenCV's
/// YAML parser, which can abort the process on a hostile file, never sees the file itself.
Expected<stereo::Calibration> read_opencv_calibration(const std::filesystem::path& path,
                                                      const YAML::Node& root);

}  // namespace stereomap::io
