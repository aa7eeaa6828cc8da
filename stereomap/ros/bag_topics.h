#pragma once
// Where a ROS bag's (or a live robot's) data are: topics and frames, with stereo_image_proc's
// and REP-105's names as defaults (docs/ros.md). No ROS header: the command line includes this
// in builds without ROS too, so that `run --help` is the same in every build.

#include <filesystem>
#include <string>

namespace stereomap::ros {

struct BagTopicOptions {
  std::string left_image = "/stereo/left/image_rect";   ///< sensor_msgs/Image or CompressedImage
  std::string right_image = "/stereo/right/image_rect";
  std::string left_info = "/stereo/left/camera_info";   ///< sensor_msgs/CameraInfo
  std::string right_info = "/stereo/right/camera_info";
  std::string odom = "/odom";            ///< nav_msgs/Odometry; else tf odom_frame → base_frame
  std::string tf = "/tf";
  std::string tf_static = "/tf_static";  ///< base_frame → the left camera's optical frame
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";  ///< its origin is taken to be on the floor
};

/// True for a path that names a ROS 1 bag (ends in ".bag").
inline bool is_bag_path(const std::filesystem::path& path) { return path.extension() == ".bag"; }

}  // namespace stereomap::ros
