#pragma once
// ROS camera_info YAML, as ROS camera_calibration (and camera_calibration_parsers) write it: one
// file per camera, so a stereo pair is two files. read_calibration() reads a pair through here;
// `stereomap calibrate --camera-info DIR` writes one. Keys, units and the pair rule:
// docs/formats.md#ros-camera_info.

#include <filesystem>

#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io {

/// The right camera's file for the left camera's `left`: the same folder, and the file name with
/// its last "left" (in any case) replaced by "right" in the same case (left.yaml → right.yaml,
/// cam_Left_info.yaml → cam_Right_info.yaml). An error when the name has no "left".
Expected<std::filesystem::path> camera_info_partner(const std::filesystem::path& left);

/// Reads the pair whose left file is `left` (the right one by camera_info_partner). Each
/// camera's K, D, R (rectification_matrix) and P become K1/D1/R1/P1 and K2/D2/R2/P2; R and T
/// between the raw cameras are derived from R1, R2 and the baseline. The baseline is
/// -P_right[0][3] / P_right[0][0] in metres (the ROS unit), stored in mm. When neither camera
/// needs remapping (no distortion, R identity, K equal to P's camera matrix) the pair is
/// `rectified`. Errors name the file and the key.
Expected<stereo::Calibration> read_camera_info_pair(const std::filesystem::path& left);

/// Writes `dir`/left.yaml and `dir`/right.yaml (creating `dir`), each atomically. A raw
/// calibration's D must fit a ROS model: plumb_bob (up to 5 coefficients) or
/// rational_polynomial (8).
Status write_camera_info_pair(const std::filesystem::path& dir, const stereo::Calibration& calib);

}  // namespace stereomap::io
