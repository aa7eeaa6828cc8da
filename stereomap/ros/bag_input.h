#pragma once
// A ROS 1 bag as `stereomap run`'s input (docs/ros.md): rectified stereo images paired by their
// header stamps, the rig from the two CameraInfo topics, the robot's pose from nav_msgs/Odometry
// (or tf odom → base_link), and the camera's mount from /tf_static (base_link → the left
// camera's optical frame, REP-103: z forward, x right, y down).

#include <filesystem>
#include <optional>
#include <vector>
#include <string>

#include "stereomap/core/geometry.h"
#include "stereomap/pipeline/inputs.h"
#include "stereomap/ros/bag_file.h"
#include "stereomap/ros/bag_topics.h"

namespace stereomap::ros {

/// Opens a bag as an input: checks the topics, reads the CameraInfo pair, the odometry and the
/// mount, and streams the image pairs. Errors are one line naming the bag and the problem.
Expected<pipeline::OpenedInput> open_bag_input(const std::filesystem::path& bag,
                                               const BagTopicOptions& topics,
                                               const pipeline::PipelineConfig& config);

/// The rectified rig of a CameraInfo pair: fx, fy, cx, cy from the left P, the baseline from the
/// right P (P[3] = −fx·B, metres). Refuses a pair that is not rectified (distortion with a
/// rectification R other than the identity), of two sizes, or whose P matrices disagree;
/// `where` prefixes the messages.
Expected<StereoRig> rig_from_camera_info(const CameraInfoMsg& left, const CameraInfoMsg& right,
                                         const std::string& where);

/// The chain of transforms from `base` down to `frame` (as /tf_static gives them), composed;
/// nullopt when the frames do not connect. A later transform of the same child replaces.
std::optional<TransformMsg> transform_chain(const std::vector<TransformMsg>& transforms,
                                            const std::string& base, const std::string& frame);

/// The mount of a camera whose optical frame sits at `base_to_optical` in the base frame
/// (REP-103 optical axes). Refuses a camera rolled about its optical axis (the mount has yaw and
/// tilt only). Lengths are kept to 1e-6 mm and angles to 1e-6 degrees.
Expected<Mount> mount_from_transform(const TransformMsg& base_to_optical, const std::string& where);

/// The transform base → optical frame of `mount` (what a robot's /tf_static says).
TransformMsg transform_of_mount(const Mount& mount, const std::string& base_frame,
                                const std::string& optical_frame);

}  // namespace stereomap::ros
