#pragma once
// Fixed valid files that a harness puts beside the file it fuzzes (a data set folder needs a
// calib.yaml; sonar.csv needs a poses.csv). Copied from docs/formats.md and
// docs/dataset-format.md.

#include <string>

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

/// A ROS map's YAML naming `map.pgm` beside it, 100 mm cells, origin on the cell grid.
inline constexpr const char* kMapYaml = R"(image: map.pgm
resolution: 0.1
origin: [-0.2, -0.1, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
)";

/// A 4×3 binary PGM with an occupied (0), a free (254) and unknown (205) cells: the picture
/// kMapYaml and the fuzzed YAMLs name.
inline std::string small_map_pgm() {
  std::string pgm = "P5\n4 3\n255\n";
  const unsigned char cells[12] = {0, 254, 254, 205, 254, 0, 254, 205, 205, 205, 0, 254};
  pgm.append(reinterpret_cast<const char*>(cells), sizeof cells);
  return pgm;
}

}  // namespace stereomap::fuzz
