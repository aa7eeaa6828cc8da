#pragma once
// calib.yaml: the stereo camera's calibration, shared by data sets (the simulator writes it),
// `stereomap calibrate` (writes it) and `run`/`disparity`/`rectify` (read it, or a ROS
// camera_info pair, or an OpenCV stereo file). Formats in docs/formats.md#calibyaml and
// docs/formats.md#calibration-formats.

#include <filesystem>
#include <optional>

#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io {

/// Reads and validates a calibration in any format stereomap accepts, told apart by content:
/// calib.yaml, a ROS camera_info pair (`path` is the left camera's file; camera_info.h) or an
/// OpenCV stereo FileStorage file (opencv_calib.h). Errors name the file and the field; a file
/// in none of the formats names the formats tried (docs/formats.md#calibration-formats).
Expected<stereo::Calibration> read_calibration(const std::filesystem::path& path);

/// Writes calib.yaml atomically.
Status write_calibration(const std::filesystem::path& path, const stereo::Calibration& calib);

}  // namespace stereomap::io
