#pragma once
// Fixed valid files that a harness puts beside the file it fuzzes (a data set folder needs a
// calib.yaml; sonar.csv needs a poses.csv). Copied from docs/formats.md and
// docs/dataset-format.md.

namespace stereomap::fuzz {

inline constexpr const char* kCalibYaml = R"(format: stereomap-calib/1
image_width: 320
image_height: 240
rectified: true
fx: 250
fy: 250
cx: 159.5
cy: 119.5
baseline_mm: 90
mount:
  yaw_deg: 270
  offset_x_mm: 216
  offset_y_mm: 0
  height_mm: 470
  tilt_deg: 0
)";

inline constexpr const char* kPosesCsv =
    "frame,time_s,x_mm,y_mm,theta_deg,true_x_mm,true_y_mm,true_theta_deg\n"
    "0,0.0000,0.000,0.000,90.0000,0.000,0.000,90.0000\n"
    "1,0.1000,0.000,30.000,90.0000,0.000,30.000,90.0000\n";

}  // namespace stereomap::fuzz
