#pragma once
// What `stereomap run` accepts as INPUT, and how each becomes a FrameSource with its camera:
//   DIR with calib.yaml + left/ + right/ + poses.csv   a stereomap data set (the simulator's)
//   DIR with calib.txt + image_0/ + image_1/           the KITTI odometry layout
//   LEFT RIGHT (two image files)                       a single pair, static camera
//   FILE (video) or camera:N                           side-by-side stereo video
// Raw (unrectified) calibrations are rectified frame by frame with maps computed once.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereomap/io/frame_source.h"
#include "stereomap/mapping/sonar.h"
#include "stereomap/pipeline/config.h"

namespace stereomap::pipeline {

struct InputSpec {
  std::vector<std::string> paths;                 ///< one or two, as on the command line
  std::optional<std::filesystem::path> calib;     ///< calib.yaml for pairs and video
  std::optional<std::filesystem::path> poses_csv; ///< odometry for video (poses.csv layout)
};

struct OpenedInput {
  std::unique_ptr<io::FrameSource> source;
  StereoRig rig;          ///< of the rectified images the source yields
  Mount mount;            ///< after the config's overrides
  std::optional<std::filesystem::path> ground_truth;  ///< gt/ of a simulated data set
  std::vector<mapping::SonarSensor> sonar_ring;       ///< when the input has sonar
  std::string kind;       ///< "dataset", "kitti", "pair", "video"
  std::string name;       ///< what summary.json calls the input
  std::vector<std::string> notes;  ///< things the reader accepted but the user should know
};

/// Opens the input; errors name the file and the problem.
Expected<OpenedInput> open_input(const InputSpec& spec, const PipelineConfig& config);

/// Reads a poses CSV (`run --poses`) into odometry poses, one per record in file order: the
/// CSV rules of docs/formats.md#csv-files, an optional header, and the columns frame, time_s,
/// x_mm, y_mm, theta_deg by the header's names when it has them, else the first five in order.
Expected<std::vector<Pose2D>> read_poses_csv(const std::filesystem::path& path);

}  // namespace stereomap::pipeline
